#include "athletes/tensor_map.hpp"

#include <fcntl.h>
#include <unistd.h>

#include <cstdio>
#include <cstring>
#include <fstream>
#include <stdexcept>

namespace fs = std::filesystem;

namespace athletes {
namespace {

constexpr char kMagic[8] = {'A', 'T', 'H', 'L', 'T', 'M', '0', '1'};

void put_u64(std::string& out, std::uint64_t v) { out.append(reinterpret_cast<const char*>(&v), 8); }

std::uint64_t get_u64(const std::string& in, std::size_t& pos) {
  if (pos + 8 > in.size()) throw std::runtime_error("truncated");
  std::uint64_t v;
  std::memcpy(&v, in.data() + pos, 8);
  pos += 8;
  return v;
}

// FNV-1a over the payload: detects a torn or corrupted file on load.
std::uint64_t checksum(const char* data, std::size_t n) {
  std::uint64_t h = 1469598103934665603ULL;
  for (std::size_t i = 0; i < n; ++i) h = (h ^ static_cast<unsigned char>(data[i])) * 1099511628211ULL;
  return h;
}

void fsync_path(const fs::path& p, int flags) {
  int fd = ::open(p.c_str(), flags);
  if (fd >= 0) {
    ::fsync(fd);
    ::close(fd);
  }
}

}  // namespace

void write_file_atomically(const fs::path& file, const std::string& content) {
  fs::path tmp = file;
  tmp += ".tmp";
  {
    std::ofstream out(tmp, std::ios::binary | std::ios::trunc);
    if (!out) throw std::runtime_error("cannot write " + tmp.string());
    out.write(content.data(), static_cast<std::streamsize>(content.size()));
    out.flush();
    if (!out) {  // a full disk: nothing of the partial write is left behind
      out.close();
      std::error_code ec;
      fs::remove(tmp, ec);
      throw std::runtime_error("cannot write " + tmp.string());
    }
  }
  fsync_path(tmp, O_RDONLY);
  fs::rename(tmp, file);
  fsync_path(file.parent_path().empty() ? fs::path(".") : file.parent_path(), O_RDONLY | O_DIRECTORY);
}

void save_tensor_map(const TensorMap& map, const fs::path& file) {
  std::string payload;
  put_u64(payload, map.size());
  for (const auto& [name, t0] : map) {
    at::Tensor t = t0.detach().cpu().contiguous();
    put_u64(payload, name.size());
    payload += name;
    put_u64(payload, static_cast<std::uint64_t>(t.scalar_type()));
    put_u64(payload, static_cast<std::uint64_t>(t.dim()));
    for (auto s : t.sizes()) put_u64(payload, static_cast<std::uint64_t>(s));
    const std::size_t bytes = t.numel() * t.element_size();
    put_u64(payload, bytes);
    if (bytes > 0) payload.append(static_cast<const char*>(t.data_ptr()), bytes);
  }
  std::string out(kMagic, 8);
  put_u64(out, payload.size());
  put_u64(out, checksum(payload.data(), payload.size()));
  out += payload;
  write_file_atomically(file, out);
}

TensorMap load_tensor_map(const fs::path& file) {
  std::ifstream in(file, std::ios::binary);
  if (!in) throw std::runtime_error("cannot open " + file.string());
  std::string all((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  try {
    if (all.size() < 24 || std::memcmp(all.data(), kMagic, 8) != 0) throw std::runtime_error("not a tensor map file");
    std::size_t pos = 8;
    const auto size = get_u64(all, pos);
    const auto sum = get_u64(all, pos);
    if (pos + size != all.size()) throw std::runtime_error("truncated");
    if (checksum(all.data() + pos, size) != sum) throw std::runtime_error("checksum mismatch");
    TensorMap map;
    const auto count = get_u64(all, pos);
    for (std::uint64_t i = 0; i < count; ++i) {
      const auto name_len = get_u64(all, pos);
      std::string name = all.substr(pos, name_len);
      pos += name_len;
      const auto dtype = static_cast<c10::ScalarType>(get_u64(all, pos));
      const auto dim = get_u64(all, pos);
      std::vector<std::int64_t> sizes(dim);
      for (auto& s : sizes) s = static_cast<std::int64_t>(get_u64(all, pos));
      const auto bytes = get_u64(all, pos);
      if (pos + bytes > all.size()) throw std::runtime_error("truncated");
      at::Tensor t = at::empty(sizes, at::TensorOptions().dtype(dtype));
      if (static_cast<std::uint64_t>(t.numel() * t.element_size()) != bytes) throw std::runtime_error("size mismatch");
      if (bytes > 0) std::memcpy(t.data_ptr(), all.data() + pos, bytes);  // an empty tensor has no storage
      pos += bytes;
      map.emplace(std::move(name), std::move(t));
    }
    return map;
  } catch (const std::runtime_error& e) {
    throw std::runtime_error("checkpoint " + file.string() + " is unreadable: " + e.what());
  }
}

const at::Tensor& require(const TensorMap& map, const std::string& key) {
  auto it = map.find(key);
  if (it == map.end()) throw std::runtime_error("checkpoint has no entry '" + key + "'");
  return it->second;
}

TensorMap load_checkpoint(const std::filesystem::path& file) {
  TensorMap s = load_tensor_map(file);
  const auto format = s.find("checkpoint_format");
  const std::int64_t found = format == s.end() ? 1 : format->second.item<std::int64_t>();
  if (found != kCheckpointFormat)
    throw std::runtime_error(file.string() + " was written by another version of Athletes (checkpoint format " + std::to_string(found) +
                             ", this one reads " + std::to_string(kCheckpointFormat) + "): it cannot be loaded; start a new run");
  return s;
}

}  // namespace athletes

#include <algorithm>
#include "athletes/run_directory.hpp"

#include <chrono>
#include <cmath>
#include <ctime>
#include <iomanip>
#include <sstream>
#include <stdexcept>

#include "athletes/csv.hpp"
#include "athletes/tensor_map.hpp"

namespace fs = std::filesystem;

namespace athletes {
namespace {

std::string number(double v) {
  if (!std::isfinite(v)) return std::isnan(v) ? "nan" : (v > 0 ? "inf" : "-inf");
  std::ostringstream s;
  s << std::setprecision(10) << v;
  return s.str();
}

std::string json_number(double v) {
  if (!std::isfinite(v)) return "null";
  return number(v);
}

std::string escape(const std::string& s) {
  std::string out;
  for (char c : s) {
    if (c == '"' || c == '\\') out += '\\';
    if (c == '\n') {
      out += "\\n";
      continue;
    }
    out += c;
  }
  return out;
}

}  // namespace

std::string to_json(const Metrics& m) {
  std::string out = "{";
  bool first = true;
  for (const auto& [k, v] : m) {
    if (!first) out += ", ";
    first = false;
    out += "\"" + escape(k) + "\": " + json_number(v);
  }
  return out + "}";
}

RunDirectory::RunDirectory(fs::path path, bool resume) : path_(std::move(path)) {
  std::error_code ec;
  if (resume) {
    if (!fs::is_directory(path_, ec)) throw std::runtime_error("no run directory " + path_.string() + " to resume");
    std::ifstream in(file("metrics.csv"));
    std::string header;
    if (std::getline(in, header)) columns_ = split_csv_line(header);
  } else {
    if (fs::exists(path_, ec) && !fs::is_empty(path_, ec))
      throw std::runtime_error("run directory " + path_.string() + " exists and is not empty (use --resume to continue it)");
    fs::create_directories(path_);
  }
  fs::create_directories(checkpoint_dir());
}

fs::path RunDirectory::default_path(const fs::path& config_file) {
  auto now = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  std::tm tm{};
  localtime_r(&now, &tm);
  std::ostringstream name;
  std::string stem = config_file.parent_path().filename().string();
  stem = stem.empty() || stem == "configs" ? config_file.stem().string() : stem + "-" + config_file.stem().string();
  name << stem << "-" << std::put_time(&tm, "%Y%m%d-%H%M%S");
  fs::path p = fs::path("runs") / name.str();
  for (int k = 1; fs::exists(p); ++k) p = fs::path("runs") / (name.str() + "-" + std::to_string(k));
  return p;
}

bool is_step_checkpoint(const fs::path& file) {
  // Temporaries end in .tmp; best.ckpt is not one of the steps.
  return file.extension() == ".ckpt" && file.filename().string().rfind("step-", 0) == 0;
}

fs::path RunDirectory::latest_checkpoint() const {
  fs::path newest;
  std::error_code ec;
  for (const auto& f : fs::directory_iterator(checkpoint_dir(), ec)) {
    if (!is_step_checkpoint(f.path())) continue;
    if (newest.empty() || f.path().filename() > newest.filename()) newest = f.path();
  }
  return newest;
}

fs::path RunDirectory::checkpoint(const std::string& which) const {
  if (which == "last") {
    fs::path f = latest_checkpoint();
    if (f.empty()) throw std::runtime_error("no checkpoint in " + checkpoint_dir().string());
    return f;
  }
  const fs::path f = which == "best" ? best_checkpoint() : fs::path(which);
  if (!fs::is_regular_file(f))
    throw std::runtime_error(which == "best" ? "no best.ckpt in " + checkpoint_dir().string() + " (the run was never evaluated)"
                                             : "no checkpoint file " + f.string() + " (give best, last or a file)");
  return f;
}

void RunDirectory::write_config(const std::string& yaml) const { write_file_atomically(file("config.yaml"), yaml); }

void RunDirectory::append_metrics(const Metrics& row) {
  std::vector<std::string> added;
  for (const auto& [k, v] : row)
    if (std::find(columns_.begin(), columns_.end(), k) == columns_.end()) added.push_back(k);
  if (!added.empty() && !columns_.empty()) {
    // A metric that first appears later (an agent's first update after the first report):
    // rewrite the file atomically with the wider header, earlier rows left empty there.
    std::ifstream in(file("metrics.csv"));
    std::string line, content;
    std::getline(in, line);
    for (const auto& k : added) columns_.push_back(k);
    for (std::size_t i = 0; i < columns_.size(); ++i) content += (i ? "," : "") + columns_[i];
    content += "\n";
    while (std::getline(in, line)) content += line + std::string(added.size(), ',') + "\n";
    in.close();
    write_file_atomically(file("metrics.csv"), content);
    added.clear();
  }
  const bool fresh = columns_.empty();
  if (fresh) {
    // The step counter first, the rest in name order.
    columns_ = added;
    auto steps = std::find(columns_.begin(), columns_.end(), "env_steps");
    if (steps != columns_.end()) std::rotate(columns_.begin(), steps, steps + 1);
  }
  std::ofstream out(file("metrics.csv"), std::ios::app);
  if (fresh) {
    for (std::size_t i = 0; i < columns_.size(); ++i) out << (i ? "," : "") << columns_[i];
    out << "\n";
  }
  for (std::size_t i = 0; i < columns_.size(); ++i) {
    auto it = row.find(columns_[i]);
    out << (i ? "," : "") << (it == row.end() ? "" : number(it->second));
  }
  out << "\n";
}

void RunDirectory::event(const std::string& type, const Metrics& values, const std::string& message) {
  std::ofstream out(file("events.jsonl"), std::ios::app);
  auto now = std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
  out << "{\"time\": " << std::setprecision(15) << now << ", \"event\": \"" << escape(type) << "\"";
  if (!message.empty()) out << ", \"message\": \"" << escape(message) << "\"";
  out << ", \"values\": " << to_json(values) << "}\n";
}

void RunDirectory::write_summary(const Metrics& summary) const {
  write_file_atomically(file("summary.json"), to_json(summary) + "\n");
}

void RunDirectory::truncate_after(double env_steps) {
  // metrics.csv: keep rows whose env_steps column is <= env_steps.
  std::ifstream in(file("metrics.csv"));
  std::string header, line, kept;
  if (std::getline(in, header)) {
    auto cols = split_csv_line(header);
    std::size_t col = std::find(cols.begin(), cols.end(), "env_steps") - cols.begin();
    kept = header + "\n";
    while (std::getline(in, line)) {
      auto cells = split_csv_line(line);
      if (col < cells.size() && !cells[col].empty() && std::stod(cells[col]) > env_steps) continue;
      kept += line + "\n";
    }
    in.close();
    write_file_atomically(file("metrics.csv"), kept);
  }
}

}  // namespace athletes

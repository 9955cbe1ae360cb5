#include "athletes/tools/gif_writer.hpp"

#include <fcntl.h>
#include <gif_lib.h>
#include <unistd.h>

#include <algorithm>
#include <cstdint>
#include <stdexcept>
#include <system_error>
#include <vector>

namespace athletes {

struct GifWriter::File {
  GifFileType* gif = nullptr;
  RgbImage previous;  // the last frame added (its true colours)
};

namespace {

[[noreturn]] void fail(const std::filesystem::path& path, const char* what, int error) {
  const char* reason = GifErrorString(error);
  throw std::runtime_error("cannot write " + path.string() + ": " + what + " (" + (reason ? reason : "giflib error") + ")");
}

struct Rect {
  int left, top, width, height;
};

// The smallest rectangle holding every pixel that differs from `previous` (1 × 1 if none does).
Rect changed_rect(const RgbImage& frame, const RgbImage& previous) {
  int x0 = frame.width, y0 = frame.height, x1 = -1, y1 = -1;
  for (int y = 0; y < frame.height; ++y) {
    const std::uint8_t* a = &frame.pixels[static_cast<std::size_t>(y) * frame.width * 3];
    const std::uint8_t* b = &previous.pixels[static_cast<std::size_t>(y) * frame.width * 3];
    for (int x = 0; x < frame.width; ++x)
      if (a[3 * x] != b[3 * x] || a[3 * x + 1] != b[3 * x + 1] || a[3 * x + 2] != b[3 * x + 2]) {
        x0 = std::min(x0, x);
        x1 = std::max(x1, x);
        y0 = std::min(y0, y);
        y1 = std::max(y1, y);
      }
  }
  if (x1 < 0) return {0, 0, 1, 1};
  return {x0, y0, x1 - x0 + 1, y1 - y0 + 1};
}

}  // namespace

GifWriter::GifWriter(std::filesystem::path path, int width, int height)
    : file_(std::make_unique<File>()), path_(std::move(path)), width_(width), height_(height) {
  if (width <= 0 || height <= 0 || width > 65535 || height > 65535)
    throw std::invalid_argument("a GIF frame must be 1..65535 pixels a side, not " + std::to_string(width) + " × " +
                                std::to_string(height));
  partial_ = path_;
  partial_ += ".partial";
  // Opened here rather than by EGifOpenFileName, which would create the file readable by its owner only.
  const int fd = ::open(partial_.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0666);
  if (fd < 0) throw std::system_error(errno, std::generic_category(), "cannot write " + partial_.string());
  int error = 0;
  file_->gif = EGifOpenFileHandle(fd, &error);
  if (!file_->gif) {
    ::close(fd);
    fail(path_, "open", error);
  }
  EGifSetGifVersion(file_->gif, true);  // GIF89a: delays and the loop extension
  if (EGifPutScreenDesc(file_->gif, width, height, 8, 0, nullptr) == GIF_ERROR) fail(path_, "screen", file_->gif->Error);
  // The Netscape extension: loop forever.
  const unsigned char loop[3] = {1, 0, 0};
  if (EGifPutExtensionLeader(file_->gif, APPLICATION_EXT_FUNC_CODE) == GIF_ERROR ||
      EGifPutExtensionBlock(file_->gif, 11, "NETSCAPE2.0") == GIF_ERROR ||
      EGifPutExtensionBlock(file_->gif, 3, loop) == GIF_ERROR || EGifPutExtensionTrailer(file_->gif) == GIF_ERROR)
    fail(path_, "loop extension", file_->gif->Error);
}

GifWriter::~GifWriter() {
  if (file_ && file_->gif) {
    int error = 0;
    EGifCloseFile(file_->gif, &error);
    std::error_code ignored;
    std::filesystem::remove(partial_, ignored);
  }
}

void GifWriter::add_frame(const RgbImage& frame, int delay_centiseconds) {
  if (!file_->gif) throw std::logic_error("GifWriter: frame added after close()");
  if (frame.width != width_ || frame.height != height_ || frame.pixels.size() != 3u * width_ * height_)
    throw std::invalid_argument("GIF frame of " + std::to_string(frame.width) + " × " + std::to_string(frame.height) +
                                " in an animation of " + std::to_string(width_) + " × " + std::to_string(height_));
  // After the first frame only the rectangle that changed is stored; the rest stays on screen
  // (disposal "do not"). Classic-control pictures shrink ~10x so.
  const Rect rect = frames_ == 0 ? Rect{0, 0, width_, height_} : changed_rect(frame, file_->previous);
  const std::size_t n = static_cast<std::size_t>(rect.width) * static_cast<std::size_t>(rect.height);
  std::vector<GifByteType> r(n), g(n), b(n), indices(n);
  for (int y = 0; y < rect.height; ++y)
    for (int x = 0; x < rect.width; ++x) {
      const std::uint8_t* p = &frame.pixels[(static_cast<std::size_t>(rect.top + y) * width_ + rect.left + x) * 3];
      const std::size_t i = static_cast<std::size_t>(y) * rect.width + x;
      r[i] = p[0];
      g[i] = p[1];
      b[i] = p[2];
    }
  GifColorType colors[256] = {};
  int palette_size = 256;
  if (GifQuantizeBuffer(static_cast<unsigned>(rect.width), static_cast<unsigned>(rect.height), &palette_size, r.data(),
                        g.data(), b.data(), indices.data(), colors) == GIF_ERROR)
    throw std::runtime_error("cannot write " + path_.string() + ": colour quantisation failed");
  // giflib's median cut works on 5-bit channels (white comes out as 248): each palette entry
  // becomes the mean of the true colours it stands for.
  std::uint64_t sums[256][3] = {}, counts[256] = {};
  for (std::size_t i = 0; i < n; ++i) {
    const int k = indices[i];
    sums[k][0] += r[i];
    sums[k][1] += g[i];
    sums[k][2] += b[i];
    ++counts[k];
  }
  for (int k = 0; k < 256; ++k)
    if (counts[k]) {
      const std::uint64_t half = counts[k] / 2;
      colors[k] = {static_cast<GifByteType>((sums[k][0] + half) / counts[k]),
                   static_cast<GifByteType>((sums[k][1] + half) / counts[k]),
                   static_cast<GifByteType>((sums[k][2] + half) / counts[k])};
    }
  ColorMapObject* palette = GifMakeMapObject(256, colors);
  if (!palette) throw std::bad_alloc();

  GraphicsControlBlock control{};
  control.DisposalMode = DISPOSE_DO_NOT;
  control.UserInputFlag = false;
  control.DelayTime = delay_centiseconds;
  control.TransparentColor = NO_TRANSPARENT_COLOR;
  GifByteType extension[4];
  EGifGCBToExtension(&control, extension);
  bool ok = EGifPutExtension(file_->gif, GRAPHICS_EXT_FUNC_CODE, 4, extension) != GIF_ERROR &&
            EGifPutImageDesc(file_->gif, rect.left, rect.top, rect.width, rect.height, false, palette) != GIF_ERROR;
  for (int y = 0; ok && y < rect.height; ++y)
    ok = EGifPutLine(file_->gif, indices.data() + static_cast<std::size_t>(y) * rect.width, rect.width) != GIF_ERROR;
  GifFreeMapObject(palette);
  if (!ok) fail(path_, "frame", file_->gif->Error);
  file_->previous = frame;
  ++frames_;
}

int GifWriter::close() {
  if (!file_->gif) return frames_;
  int error = 0;
  const int status = EGifCloseFile(file_->gif, &error);  // frees the handle (and closes the file) whatever it returns
  file_->gif = nullptr;
  if (status == GIF_ERROR) {
    std::error_code ignored;
    std::filesystem::remove(partial_, ignored);
    fail(path_, "close", error);
  }
  std::filesystem::rename(partial_, path_);
  return frames_;
}

}  // namespace athletes

#pragma once
// An animated GIF written frame by frame (giflib): each frame gets its own 256-colour palette
// (median cut), the animation loops. The file appears under its name only once closed, so an
// interrupted render never leaves a truncated GIF behind.
#include <filesystem>
#include <memory>

#include "athletes/render.hpp"

namespace athletes {

class GifWriter {
 public:
  /// Opens `path` for frames of `width` × `height`; throws if it cannot be written.
  GifWriter(std::filesystem::path path, int width, int height);
  ~GifWriter();  // without close(): the partial file is removed
  GifWriter(const GifWriter&) = delete;
  GifWriter& operator=(const GifWriter&) = delete;

  /// Appends a frame shown for `delay_centiseconds` (GIF's unit; viewers treat < 2 as 10).
  void add_frame(const RgbImage& frame, int delay_centiseconds);
  /// Finishes the file and moves it into place. Returns the number of frames.
  int close();

 private:
  struct File;
  std::unique_ptr<File> file_;
  std::filesystem::path path_, partial_;
  int width_, height_, frames_ = 0;
};

}  // namespace athletes

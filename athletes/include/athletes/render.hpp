#pragma once
// Pictures of environments (Gymnasium's render_mode="rgb_array"). A picture is drawn from the
// generalised state (q, q̇) and the physical input last applied -- all a physical system's look
// depends on -- so a surrogate of an environment is drawn by the environment's own renderer.
#include <cstdint>
#include <memory>
#include <span>
#include <string>
#include <vector>

namespace athletes {

/// An RGB picture, 8 bits a channel, rows from the top.
struct RgbImage {
  int width = 0, height = 0;
  std::vector<std::uint8_t> pixels;  // [height][width][3]
  void resize(int w, int h) {
    width = w;
    height = h;
    pixels.assign(static_cast<std::size_t>(w) * static_cast<std::size_t>(h) * 3, 0);
  }
};

struct RenderSize {
  int width = 0, height = 0;
};

/// How an environment is shown: Gymnasium's picture size and metadata["render_fps"].
struct RenderInfo {
  RenderSize size;
  double fps = 30;
};

/// Draws one system; holds whatever drawing state (surfaces, a GL context) it needs.
class StateRenderer {
 public:
  virtual ~StateRenderer() = default;
  virtual RenderSize size() const = 0;
  /// Draws the system at `state` (q, q̇: 2N values) under `input` (the physical input last
  /// applied, U values; zeros before the first step) into `out` (resized to size()).
  virtual void draw(std::span<const double> state, std::span<const double> input, RgbImage& out) = 0;
};

/// The facet of an environment that can be drawn.
class RenderableEnvironment {
 public:
  virtual ~RenderableEnvironment() = default;
  virtual RenderInfo render_info() const = 0;
  /// A renderer of pictures of `size` (0 × 0: render_info().size).
  virtual std::unique_ptr<StateRenderer> make_renderer(RenderSize size) const = 0;
};

/// Writes `lines` of text in the top-left corner of `image`, on a translucent band (the step, the
/// return so far and the action of an episode's frame).
void draw_caption(RgbImage& image, const std::vector<std::string>& lines);

}  // namespace athletes

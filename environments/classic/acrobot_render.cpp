// Acrobot's picture: gymnasium/envs/classic_control/acrobot.py render(), 500 × 500 at 15 fps:
// the two links from the fixed joint, and the line the tip must rise above.
#include <cairo.h>

#include <cmath>

#include "environments/classic/acrobot.hpp"
#include "environments/classic/cairo_renderer.hpp"

namespace athletes::classic::acrobot {

namespace {

constexpr double kL2 = 1.0;  // LINK_LENGTH_2 (the dynamics need only the first link's length)

class AcrobotRenderer final : public CairoRenderer {
 public:
  explicit AcrobotRenderer(RenderSize size) : CairoRenderer({500, 500}, size) {}

 private:
  // state = (θ1, θ2, θ̇1, θ̇2); θ1 = 0 hanging down.
  void paint(_cairo* cr, std::span<const double> state, std::span<const double>) const override {
    const double bound = kL1 + kL2 + 0.2, scale = 500 / (2 * bound), offset = 250;
    const double s0 = state[0], s1 = state[1];
    // Gymnasium computes p = (−l cos θ, l sin θ) and swaps the axes.
    const Point p1{kL1 * std::sin(s0) * scale, -kL1 * std::cos(s0) * scale};
    const Point joints[2] = {{0, 0}, p1};
    const double angles[2] = {s0 - M_PI / 2, s0 + s1 - M_PI / 2}, lengths[2] = {kL1 * scale, kL2 * scale};
    stroke_line(cr, {-2.2 * scale + offset, 1.0 * scale + offset}, {2.2 * scale + offset, 1.0 * scale + offset}, {0, 0, 0});
    for (int k = 0; k < 2; ++k) {
      const Point at{joints[k].first + offset, joints[k].second + offset};
      const double w = 0.1 * scale;
      fill_rotated_polygon(cr, {{0, w}, {0, -w}, {lengths[k], -w}, {lengths[k], w}}, angles[k], at, {0, 204, 204});
      fill_circle(cr, at, w, {204, 204, 0});
    }
  }
};

}  // namespace

RenderInfo Model::render_info() { return {{500, 500}, 15}; }
std::unique_ptr<StateRenderer> Model::renderer(RenderSize size) { return std::make_unique<AcrobotRenderer>(size); }

}  // namespace athletes::classic::acrobot

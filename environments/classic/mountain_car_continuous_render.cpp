// MountainCarContinuous's picture: gymnasium/envs/classic_control/continuous_mountain_car.py
// render(), 600 × 400 at 30 fps: the hill, the car tilted with the slope, the flag at the goal.
#include <cairo.h>

#include <cmath>

#include "environments/classic/cairo_renderer.hpp"
#include "environments/classic/mountain_car_continuous.hpp"

namespace athletes::classic::mountain_car_continuous {

namespace {

double height(double position) { return std::sin(3 * position) * 0.45 + 0.55; }

class MountainCarRenderer final : public CairoRenderer {
 public:
  explicit MountainCarRenderer(RenderSize size) : CairoRenderer({600, 400}, size) {}

 private:
  // state = (position, velocity)
  void paint(_cairo* cr, std::span<const double> state, std::span<const double>) const override {
    const double scale = 600 / (kMaxPosition - kMinPosition), car_width = 40, car_height = 20, clearance = 10;
    cairo_new_path(cr);
    for (int k = 0; k < 100; ++k) {
      const double x = kMinPosition + (kMaxPosition - kMinPosition) * k / 99.0;
      cairo_line_to(cr, (x - kMinPosition) * scale, height(x) * scale);
    }
    cairo_set_source_rgb(cr, 0, 0, 0);
    cairo_set_line_width(cr, 1);
    cairo_stroke(cr);

    const double pos = state[0], tilt = std::cos(3 * pos);
    const Point at{(pos - kMinPosition) * scale, clearance + height(pos) * scale};
    const double l = -car_width / 2, r = car_width / 2, t = car_height, b = 0;
    fill_rotated_polygon(cr, {{l, b}, {l, t}, {r, t}, {r, b}}, tilt, at, {0, 0, 0});
    for (const double wx : {car_width / 4, -car_width / 4}) {
      const Point c = rotate({wx, 0}, tilt);
      fill_circle(cr, {c.first + at.first, c.second + at.second}, car_height / 2.5, {128, 128, 128});
    }
    const double flag_x = (kGoalPosition - kMinPosition) * scale, flag_y1 = height(kGoalPosition) * scale, flag_y2 = flag_y1 + 50;
    stroke_line(cr, {flag_x, flag_y1}, {flag_x, flag_y2}, {0, 0, 0});
    fill_polygon(cr, {{flag_x, flag_y2}, {flag_x, flag_y2 - 10}, {flag_x + 25, flag_y2 - 5}}, {204, 204, 0});
  }
};

}  // namespace

RenderInfo Model::render_info() { return {{600, 400}, 30}; }
std::unique_ptr<StateRenderer> Model::renderer(RenderSize size) { return std::make_unique<MountainCarRenderer>(size); }

}  // namespace athletes::classic::mountain_car_continuous

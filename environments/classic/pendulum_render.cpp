// Pendulum's picture: gymnasium/envs/classic_control/pendulum.py render(), 500 × 500 at 30 fps.
// Gymnasium blits an image of a curved arrow scaled by the last torque; here the arrow is drawn:
// an arc about the axle, its radius |u|/4 of the scale, counter-clockwise for positive torque.
#include <cairo.h>

#include <cmath>

#include "environments/classic/cairo_renderer.hpp"
#include "environments/classic/pendulum.hpp"

namespace athletes::classic::pendulum {

namespace {

class PendulumRenderer final : public CairoRenderer {
 public:
  explicit PendulumRenderer(RenderSize size) : CairoRenderer({500, 500}, size) {}

 private:
  // state = (θ, θ̇), θ = 0 upright; input = the torque.
  void paint(_cairo* cr, std::span<const double> state, std::span<const double> input) const override {
    const double bound = 2.2, scale = 500 / (2 * bound), offset = 250;
    const double rod_length = kL * scale, rod_width = 0.2 * scale;
    const double angle = state[0] + M_PI / 2;
    fill_rotated_polygon(cr, {{0, rod_width / 2}, {0, -rod_width / 2}, {rod_length, -rod_width / 2}, {rod_length, rod_width / 2}},
                         angle, {offset, offset}, {204, 77, 77});
    fill_circle(cr, {offset, offset}, rod_width / 2, {204, 77, 77});
    const Point end = rotate({rod_length, 0}, angle);
    fill_circle(cr, {end.first + offset, end.second + offset}, rod_width / 2, {204, 77, 77});
    const double u = input.empty() ? 0.0 : std::clamp(input[0], -kMaxTorque, kMaxTorque);
    if (u != 0) draw_torque_arrow(cr, {offset, offset}, scale * std::abs(u) / 4, u > 0);
    fill_circle(cr, {offset, offset}, 0.05 * scale, {0, 0, 0});
  }

  static void draw_torque_arrow(_cairo* cr, Point centre, double radius, bool counter_clockwise) {
    const double from = -0.75 * M_PI, to = 0.75 * M_PI;  // the arc's ends; its gap faces down
    cairo_new_path(cr);
    cairo_arc(cr, centre.first, centre.second, radius, from + M_PI / 2, to + M_PI / 2);
    cairo_set_source_rgb(cr, 0.15, 0.15, 0.15);
    cairo_set_line_width(cr, std::max(2.0, radius / 6));
    cairo_stroke(cr);
    // The head at the end the torque turns toward, pointing along the arc.
    const double tip = (counter_clockwise ? to : from) + M_PI / 2, direction = counter_clockwise ? 1.0 : -1.0;
    const Point p{centre.first + radius * std::cos(tip), centre.second + radius * std::sin(tip)};
    const Point along{-std::sin(tip) * direction, std::cos(tip) * direction}, out{std::cos(tip), std::sin(tip)};
    const double head = std::max(6.0, radius / 2.5);
    fill_polygon(cr,
                 {{p.first + along.first * head, p.second + along.second * head},
                  {p.first + out.first * head / 2, p.second + out.second * head / 2},
                  {p.first - out.first * head / 2, p.second - out.second * head / 2}},
                 {38, 38, 38});
  }
};

}  // namespace

RenderInfo Model::render_info() { return {{500, 500}, 30}; }
std::unique_ptr<StateRenderer> Model::renderer(RenderSize size) { return std::make_unique<PendulumRenderer>(size); }

}  // namespace athletes::classic::pendulum

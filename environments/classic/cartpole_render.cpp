// CartPole's picture: gymnasium/envs/classic_control/cartpole.py render(), 600 × 400 at 50 fps.
#include <cairo.h>

#include "environments/classic/cairo_renderer.hpp"
#include "environments/classic/cartpole.hpp"

namespace athletes::classic::cartpole {

namespace {

class CartPoleRenderer final : public CairoRenderer {
 public:
  explicit CartPoleRenderer(RenderSize size) : CairoRenderer({600, 400}, size) {}

 private:
  // state = (x, θ, ẋ, θ̇)
  void paint(_cairo* cr, std::span<const double> state, std::span<const double>) const override {
    const double width = 600, scale = width / (2 * kXThreshold);
    const double pole_width = 10, pole_length = scale * (2 * kLength), cart_width = 50, cart_height = 30;
    const double axle_offset = cart_height / 4, cart_x = state[0] * scale + width / 2, cart_y = 100;
    const double l = -cart_width / 2, r = cart_width / 2, t = cart_height / 2, b = -cart_height / 2;
    fill_polygon(cr, {{l + cart_x, b + cart_y}, {l + cart_x, t + cart_y}, {r + cart_x, t + cart_y}, {r + cart_x, b + cart_y}},
                 {0, 0, 0});
    const double pl = -pole_width / 2, pr = pole_width / 2, pt = pole_length - pole_width / 2, pb = -pole_width / 2;
    fill_rotated_polygon(cr, {{pl, pb}, {pl, pt}, {pr, pt}, {pr, pb}}, -state[1], {cart_x, cart_y + axle_offset},
                         {202, 152, 101});
    fill_circle(cr, {cart_x, cart_y + axle_offset}, pole_width / 2, {129, 132, 203});
    stroke_line(cr, {0, cart_y}, {width, cart_y}, {0, 0, 0});
  }
};

}  // namespace

RenderInfo Model::render_info() { return {{600, 400}, 50}; }
std::unique_ptr<StateRenderer> Model::renderer(RenderSize size) { return std::make_unique<CartPoleRenderer>(size); }

}  // namespace athletes::classic::cartpole

#include "environments/classic/cairo_renderer.hpp"

#include <cairo.h>

#include <cmath>
#include <stdexcept>
#include <string>

#include "athletes/cairo_image.hpp"

namespace athletes::classic {

CairoRenderer::CairoRenderer(RenderSize native, RenderSize size) : native_(native), size_(size) {
  if (size_.width == 0 && size_.height == 0) size_ = native_;
  if (size_.width <= 0 || size_.height <= 0 || size_.width > 8192 || size_.height > 8192)
    throw std::invalid_argument("a picture must be 1..8192 pixels a side, not " + std::to_string(size_.width) + " × " +
                                std::to_string(size_.height));
  surface_ = cairo_image_surface_create(CAIRO_FORMAT_RGB24, size_.width, size_.height);
  if (cairo_surface_status(static_cast<cairo_surface_t*>(surface_)) != CAIRO_STATUS_SUCCESS)
    throw std::runtime_error("cairo cannot make a picture surface");
}

CairoRenderer::~CairoRenderer() { cairo_surface_destroy(static_cast<cairo_surface_t*>(surface_)); }

void CairoRenderer::draw(std::span<const double> state, std::span<const double> input, RgbImage& out) {
  auto* surface = static_cast<cairo_surface_t*>(surface_);
  cairo_t* cr = cairo_create(surface);
  cairo_set_source_rgb(cr, 1, 1, 1);
  cairo_paint(cr);
  // Native pixels, y up (pygame draws y down and Gymnasium flips the picture at the end).
  cairo_scale(cr, static_cast<double>(size_.width) / native_.width, static_cast<double>(size_.height) / native_.height);
  cairo_translate(cr, 0, native_.height);
  cairo_scale(cr, 1, -1);
  paint(cr, state, input);
  cairo_destroy(cr);
  surface_to_image(surface, out);
}

Point rotate(Point p, double angle) {
  const double c = std::cos(angle), s = std::sin(angle);
  return {p.first * c - p.second * s, p.first * s + p.second * c};
}

namespace {
void set_colour(cairo_t* cr, Colour c) { cairo_set_source_rgb(cr, c.r / 255.0, c.g / 255.0, c.b / 255.0); }
}  // namespace

void fill_polygon(_cairo* cr, std::initializer_list<Point> points, Colour colour) {
  bool first = true;
  for (const auto& [x, y] : points) {
    if (first) cairo_move_to(cr, x, y);
    else cairo_line_to(cr, x, y);
    first = false;
  }
  cairo_close_path(cr);
  set_colour(cr, colour);
  cairo_fill(cr);
}

void fill_rotated_polygon(_cairo* cr, std::initializer_list<Point> points, double angle, Point offset, Colour colour) {
  bool first = true;
  for (const Point& p : points) {
    const auto [x, y] = rotate(p, angle);
    if (first) cairo_move_to(cr, x + offset.first, y + offset.second);
    else cairo_line_to(cr, x + offset.first, y + offset.second);
    first = false;
  }
  cairo_close_path(cr);
  set_colour(cr, colour);
  cairo_fill(cr);
}

void fill_circle(_cairo* cr, Point centre, double radius, Colour colour) {
  cairo_new_sub_path(cr);
  cairo_arc(cr, centre.first, centre.second, radius, 0, 2 * M_PI);
  set_colour(cr, colour);
  cairo_fill(cr);
}

void stroke_line(_cairo* cr, Point from, Point to, Colour colour, double width) {
  cairo_move_to(cr, from.first, from.second);
  cairo_line_to(cr, to.first, to.second);
  set_colour(cr, colour);
  cairo_set_line_width(cr, width);
  cairo_stroke(cr);
}

}  // namespace athletes::classic

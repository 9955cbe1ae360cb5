// draw_caption (render.hpp) with cairo's toy font API -- a sans-serif face from fontconfig, enough
// for a few lines of numbers -- and the copies between RgbImage and cairo surfaces.
#include <cairo.h>

#include <algorithm>
#include <cmath>

#include "athletes/cairo_image.hpp"
#include "athletes/render.hpp"

namespace athletes {

void image_to_surface(const RgbImage& image, _cairo_surface* surface) {
  cairo_surface_flush(surface);
  const int stride = cairo_image_surface_get_stride(surface);
  unsigned char* data = cairo_image_surface_get_data(surface);
  for (int y = 0; y < image.height; ++y) {
    auto* row = reinterpret_cast<std::uint32_t*>(data + y * stride);
    const std::uint8_t* p = &image.pixels[static_cast<std::size_t>(y) * image.width * 3];
    for (int x = 0; x < image.width; ++x, p += 3) row[x] = (std::uint32_t{p[0]} << 16) | (std::uint32_t{p[1]} << 8) | p[2];
  }
  cairo_surface_mark_dirty(surface);
}

void surface_to_image(_cairo_surface* surface, RgbImage& image) {
  cairo_surface_flush(surface);
  image.resize(cairo_image_surface_get_width(surface), cairo_image_surface_get_height(surface));
  const int stride = cairo_image_surface_get_stride(surface);
  const unsigned char* data = cairo_image_surface_get_data(surface);
  for (int y = 0; y < image.height; ++y) {
    const auto* row = reinterpret_cast<const std::uint32_t*>(data + y * stride);
    std::uint8_t* p = &image.pixels[static_cast<std::size_t>(y) * image.width * 3];
    for (int x = 0; x < image.width; ++x, p += 3) {
      p[0] = static_cast<std::uint8_t>(row[x] >> 16);
      p[1] = static_cast<std::uint8_t>(row[x] >> 8);
      p[2] = static_cast<std::uint8_t>(row[x]);
    }
  }
}

void draw_caption(RgbImage& image, const std::vector<std::string>& lines) {
  if (lines.empty() || image.width <= 0 || image.height <= 0) return;
  cairo_surface_t* surface = cairo_image_surface_create(CAIRO_FORMAT_RGB24, image.width, image.height);
  image_to_surface(image, surface);
  cairo_t* cr = cairo_create(surface);
  const double font = std::clamp(image.height / 28.0, 10.0, 28.0), pad = font / 2, line = font * 1.25;
  cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
  cairo_set_font_size(cr, font);
  double width = 0;
  for (const auto& text : lines) {
    cairo_text_extents_t extents;
    cairo_text_extents(cr, text.c_str(), &extents);
    width = std::max(width, extents.x_advance);
  }
  cairo_set_source_rgba(cr, 1, 1, 1, 0.75);
  cairo_rectangle(cr, 0, 0, width + 2 * pad, pad + line * static_cast<double>(lines.size()));
  cairo_fill(cr);
  cairo_set_source_rgb(cr, 0.05, 0.05, 0.05);
  for (std::size_t i = 0; i < lines.size(); ++i) {
    cairo_move_to(cr, pad, pad + line * static_cast<double>(i) + font);
    cairo_show_text(cr, lines[i].c_str());
  }
  cairo_destroy(cr);
  surface_to_image(surface, image);
  cairo_surface_destroy(surface);
}

}  // namespace athletes

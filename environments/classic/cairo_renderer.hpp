#pragma once
// The classic-control pictures, drawn with cairo as Gymnasium draws them with pygame: in the
// environment's native picture coordinates (pixels of its default size, origin bottom-left, y
// up), scaled to the requested size.
#include <initializer_list>
#include <utility>

#include "athletes/render.hpp"

struct _cairo;  // cairo_t, kept out of this header

namespace athletes::classic {

struct Colour {
  int r, g, b;  // 0..255, as Gymnasium's pygame colours
};
using Point = std::pair<double, double>;

class CairoRenderer : public StateRenderer {
 public:
  /// `native`: the picture size the drawing's coordinates are in; `size`: the output's (0: native).
  CairoRenderer(RenderSize native, RenderSize size);
  ~CairoRenderer() override;
  RenderSize size() const override { return size_; }
  void draw(std::span<const double> state, std::span<const double> input, RgbImage& out) final;

 protected:
  /// Draws on a white background, in native coordinates.
  virtual void paint(_cairo* cr, std::span<const double> state, std::span<const double> input) const = 0;

 private:
  RenderSize native_, size_;
  void* surface_;  // cairo_surface_t
};

// Drawing helpers in the current coordinates.
void fill_polygon(_cairo* cr, std::initializer_list<Point> points, Colour colour);
/// `points` rotated by `angle` (counter-clockwise, radians) about the origin, then moved by `offset`.
void fill_rotated_polygon(_cairo* cr, std::initializer_list<Point> points, double angle, Point offset, Colour colour);
void fill_circle(_cairo* cr, Point centre, double radius, Colour colour);
void stroke_line(_cairo* cr, Point from, Point to, Colour colour, double width = 1);
Point rotate(Point p, double angle);

}  // namespace athletes::classic

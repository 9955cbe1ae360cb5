#pragma once
// Copies between an RgbImage and a cairo RGB24 image surface of the same size (cairo keeps
// 0x00RRGGBB words, rows `stride` bytes apart). For the renderers and captions; cairo's types are
// forward-declared so that including this needs no cairo headers.
#include "athletes/render.hpp"

struct _cairo_surface;  // cairo_surface_t

namespace athletes {

void image_to_surface(const RgbImage& image, _cairo_surface* surface);
void surface_to_image(_cairo_surface* surface, RgbImage& image);  // resizes `image` to the surface's size

}  // namespace athletes

#pragma once
// What a renderer computes for one pixel (image_loop.h, pixel_refine.h).
#include "core/util/math.h"

namespace bs::nb {

struct PixelOut {
  double single = 0, multiple = 0;  // radiance, W/(m^2 sr)
  double tube_fraction = -1;        // < 0: not recorded
  double t_end = kInf;              // where the view ray ends (first surface), length; for pixel_refine.h
};

}  // namespace bs::nb

#pragma once
// Pinhole camera. Raster convention: pixel (0, 0) is the top-left pixel, x
// grows to the right, y downwards; continuous raster coordinates (px, py) cover
// [0, width] x [0, height], pixel (i, j) being [i, i+1] x [j, j+1].
// A pixel's value is the mean radiance over its footprint on the image plane.
#include "core/util/math.h"

namespace bs {

class Camera {
 public:
  Camera() = default;
  Camera(const Vec3& position, const Vec3& look_at, const Vec3& up, double fov_deg, int width, int height);
  int width() const { return width_; }
  int height() const { return height_; }
  const Vec3& position() const { return position_; }
  const Vec3& forward() const { return forward_; }
  // Primary ray through continuous raster position (px, py); d is unit.
  Ray generate_ray(double px, double py) const;
  // Raster position of world point p; false when p is behind the camera or
  // outside the image.
  bool project(const Vec3& p, double* px, double* py) const;
  // Area of one pixel on the image plane at unit distance along forward().
  // The solid-angle density of directions drawn uniformly over a pixel is
  // 1 / (pixel_area() * cos^3 theta), theta the angle to forward(): the
  // factor light tracing needs to splat onto pixels.
  double pixel_area() const { return pixel_size_ * pixel_size_; }

 private:
  Vec3 position_, forward_{0, 0, 1}, right_{1, 0, 0}, down_{0, -1, 0};
  double pixel_size_ = 1.0;  // pixel edge on the unit-distance image plane
  int width_ = 1, height_ = 1;
};

}  // namespace bs

#include "core/scene/camera.h"

#include "core/util/error.h"

namespace bs {

Camera::Camera(const Vec3& position, const Vec3& look_at, const Vec3& up, double fov_deg, int width,
               int height)
    : position_(position), width_(width), height_(height) {
  const Vec3 f = look_at - position;
  if (!(length(f) > 0)) throw InputError("camera.look_at must differ from camera.position");
  forward_ = normalize(f);
  const Vec3 r = cross(forward_, up);
  if (!(length(r) > 1e-12 * length(up))) throw InputError("camera.up must not be parallel to the view direction");
  right_ = normalize(r);
  down_ = cross(forward_, right_);
  pixel_size_ = 2.0 * std::tan(0.5 * fov_deg * kPi / 180.0) / height;
}

Ray Camera::generate_ray(double px, double py) const {
  const double x = (px - 0.5 * width_) * pixel_size_;
  const double y = (py - 0.5 * height_) * pixel_size_;
  return {position_, normalize(forward_ + right_ * x + down_ * y)};
}

bool Camera::project(const Vec3& p, double* px, double* py) const {
  const Vec3 d = p - position_;
  const double zc = dot(d, forward_);
  if (!(zc > 0)) return false;
  *px = dot(d, right_) / (zc * pixel_size_) + 0.5 * width_;
  *py = dot(d, down_) / (zc * pixel_size_) + 0.5 * height_;
  return *px >= 0 && *px < width_ && *py >= 0 && *py < height_;
}

}  // namespace bs

#include "render/camera.h"

#include <cmath>

namespace penumbra {

PinholeCamera::PinholeCamera(const Camera& c, int width, int height) : eye_(c.eye), width_(width), height_(height) {
  forward_ = (c.target - c.eye).normalized();
  Vec3 up = c.up.normalized();
  // A view straight along `up` has no defined roll: pick any perpendicular up instead of NaN.
  if (forward_.cross(up).norm() < 1e-9) up = std::abs(forward_.z()) < 0.9 ? Vec3::UnitZ() : Vec3::UnitY();
  right_ = forward_.cross(up).normalized();
  up_ = right_.cross(forward_);
  half_h_ = std::tan(0.5 * c.fov_deg * M_PI / 180.0);
  half_w_ = half_h_ * double(width) / double(height);
}

Ray PinholeCamera::ray(double x, double y) const {
  const double sx = (2.0 * x / width_ - 1.0) * half_w_;
  const double sy = (1.0 - 2.0 * y / height_) * half_h_;
  return {eye_, (forward_ + sx * right_ + sy * up_).normalized()};
}

bool PinholeCamera::project(const Vec3& p, Vec2& raster) const {
  const Vec3 d = p - eye_;
  const double z = d.dot(forward_);
  if (!(z > 0)) return false;
  const double sx = d.dot(right_) / z, sy = d.dot(up_) / z;
  raster = {(sx / half_w_ + 1.0) * 0.5 * width_, (1.0 - sy / half_h_) * 0.5 * height_};
  return true;
}

}  // namespace penumbra

// Basic geometric types shared by every module: points and vectors are Eigen doubles.
#pragma once
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>
#include <limits>

namespace penumbra {

using Vec2 = Eigen::Vector2d;
using Vec3 = Eigen::Vector3d;
// Linear RGB triple (radiance, irradiance, reflectance); a single number means grey.
using RGB = Eigen::Array3d;

struct Bounds3 {
  Vec3 lo = Vec3::Constant(std::numeric_limits<double>::infinity());
  Vec3 hi = Vec3::Constant(-std::numeric_limits<double>::infinity());
  void extend(const Vec3& p) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  void extend(const Bounds3& b) {
    lo = lo.cwiseMin(b.lo);
    hi = hi.cwiseMax(b.hi);
  }
  bool empty() const { return !(lo.x() <= hi.x()); }
  Vec3 diagonal() const { return hi - lo; }
  Vec3 center() const { return 0.5 * (lo + hi); }
  double extent() const { return empty() ? 0.0 : diagonal().norm(); }
};

inline bool finite(const Vec3& p) { return std::isfinite(p.x()) && std::isfinite(p.y()) && std::isfinite(p.z()); }

// Angle between two vectors, stable near 0 and pi (atan2 of |a x b| and a.b; NOTES §4).
inline double angle_between(const Vec3& a, const Vec3& b) { return std::atan2(a.cross(b).norm(), a.dot(b)); }

}  // namespace penumbra

// The 2D frame of a receiver polygon (§3.1: each receiver carries its own planar mesh).
// origin + orthonormal (u, v) spanning the polygon's plane, normal = u x v. Curves are inserted
// in (u, v) coordinates and mapped back to 3D on demand.
#pragma once
#include <vector>

#include "geometry/vec.h"

namespace penumbra {

struct ReceiverFrame {
  Vec3 origin = Vec3::Zero();
  Vec3 u = Vec3::UnitX(), v = Vec3::UnitY(), normal = Vec3::UnitZ();

  Vec2 to_2d(const Vec3& p) const {
    const Vec3 d = p - origin;
    return Vec2(d.dot(u), d.dot(v));
  }
  Vec3 to_3d(const Vec2& q) const { return origin + q.x() * u + q.y() * v; }
  // Signed distance of p from the plane (positive on the normal side).
  double height(const Vec3& p) const { return (p - origin).dot(normal); }

  // Frame of a planar polygon with the given unit normal: origin at the first vertex, u along
  // the longest edge (well conditioned), v = normal x u. Polygon vertices map to a CCW outline.
  static ReceiverFrame for_polygon(const std::vector<Vec3>& vertices, const Vec3& normal);
};

}  // namespace penumbra

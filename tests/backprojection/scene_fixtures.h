// Small hand-built scenes shared by the accel/ and backprojection/ tests (built through
// SceneBuilder like every loader).
#pragma once
#include <string>
#include <vector>

#include "scene/builder.h"

namespace penumbra::testing {

// Rectangle z = c over [x0,x1] x [y0,y1]; `down` = facing -z (CCW about -z).
inline std::vector<Vec3> rect_z(double x0, double x1, double y0, double y1, double c, bool down) {
  std::vector<Vec3> r = {{x0, y0, c}, {x1, y0, c}, {x1, y1, c}, {x0, y1, c}};
  if (down) std::swap(r[1], r[3]);
  return r;
}

// Floor [0,4]^2 at z = 0, a box [1,2]x[1,2]x[0,1], a square light [1.5,2.5]^2 at z = 3 facing down.
inline Scene box_on_floor_scene() {
  SceneBuilder b("test:box_on_floor");
  const ObjectId floor = b.add_object("floor", RGB::Constant(0.8), false);
  b.add_polygon(floor, rect_z(0, 4, 0, 4, 0, false), "floor");
  const ObjectId box = b.add_object("box", RGB::Constant(0.5), false);
  b.add_box(box, Vec3(1, 1, 0), Vec3(2, 2, 1), "box");
  b.add_emitter("light", rect_z(1.5, 2.5, 1.5, 2.5, 3, true), RGB::Constant(10), "light");
  return b.build();
}

}  // namespace penumbra::testing

namespace penumbra::testing {

// The scene edge joining the vertices at positions a and b (-1 if none).
inline EdgeId edge_between(const Scene& s, const Vec3& a, const Vec3& b) {
  for (EdgeId e = 0; e < static_cast<EdgeId>(s.edges.size()); ++e) {
    const Vec3& p = s.vertices[s.edges[e].v0];
    const Vec3& q = s.vertices[s.edges[e].v1];
    if (((p - a).norm() < 1e-12 && (q - b).norm() < 1e-12) || ((p - b).norm() < 1e-12 && (q - a).norm() < 1e-12))
      return e;
  }
  return -1;
}

}  // namespace penumbra::testing

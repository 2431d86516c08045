// Shared by the face-backprojection tests: hand scenes whose events are all emitter EV (no plane
// of a blocker face cuts the light, no two edges parallel), meshing, and per-face comparison.
#pragma once
#include <cmath>
#include <memory>

#include "accel/ray_tracer.h"
#include "backprojection/classify.h"
#include "backprojection/incremental.h"
#include "backprojection/verifier.h"
#include "events/discontinuity_mesh.h"
#include "scene/builder.h"
#include "scene/builtin.h"

namespace penumbra::testing {

// Point rotated by angle a (radians) about the vertical axis through (cx, cy).
inline Vec3 rot_z(const Vec3& p, double cx, double cy, double a) {
  const double x = p.x() - cx, y = p.y() - cy;
  return {cx + std::cos(a) * x - std::sin(a) * y, cy + std::sin(a) * x + std::cos(a) * y, p.z()};
}

// Floor z = 0 over [-6, 7]^2, square light [0, 1]^2 at z = 2 facing down.
inline SceneBuilder floor_and_square_light(const std::string& name) {
  SceneBuilder b(name);
  const ObjectId floor = b.add_object("floor", RGB::Constant(0.8), false);
  b.add_polygon(floor, {{-6, -6, 0}, {7, -6, 0}, {7, 7, 0}, {-6, 7, 0}}, "floor");
  b.add_emitter("light", {{0, 0, 2}, {0, 1, 2}, {1, 1, 2}, {1, 0, 2}}, RGB::Constant(10), "light");
  return b;
}

// A horizontal square plate of half-width h at height z, rotated by `angle` about the light's
// axis: one-sided, facing up. Small plates (h < 0.25 at z = 1) fit inside the light's
// projection, so their shadows go through every configuration: corner cut, notch, hole, splice.
inline Scene rotated_plate_scene(double h, double z, double angle) {
  SceneBuilder b = floor_and_square_light("test:rotated-plate");
  const ObjectId o = b.add_object("plate", RGB::Constant(0.5), false);
  std::vector<Vec3> q = {{0.5 - h, 0.5 - h, z}, {0.5 + h, 0.5 - h, z}, {0.5 + h, 0.5 + h, z}, {0.5 - h, 0.5 + h, z}};
  for (Vec3& p : q) p = rot_z(p, 0.5, 0.5, angle);
  b.add_polygon(o, q, "plate");
  return b.build();
}

// A convex plate tilted 20 degrees about an oblique axis; its plane meets z = 2 far from the light.
inline Scene tilted_plate_scene() {
  SceneBuilder b = floor_and_square_light("test:tilted-plate");
  const ObjectId o = b.add_object("plate", RGB::Constant(0.5), false);
  const double t = std::tan(20.0 * M_PI / 180.0);
  std::vector<Vec3> q;
  const double r = 0.35;
  for (int i = 0; i < 5; ++i) {  // a pentagon, rotated so no edge is parallel to a light edge
    const double a = 0.3 + 2 * M_PI * i / 5;
    const double x = 0.5 + r * std::cos(a), y = 0.45 + r * std::sin(a);
    q.push_back({x, y, 1.0 + t * (0.8 * (y - 0.45) + 0.6 * (x - 0.5))});
  }
  b.add_polygon(o, q, "plate");
  return b.build();
}

// A closed box floating over the floor, rotated 25 degrees about z, whose footprint holds the
// light's (no side plane cuts the light).
inline Scene floating_box_scene() {
  SceneBuilder b = floor_and_square_light("test:floating-box");
  const ObjectId o = b.add_object("box", RGB::Constant(0.5), false);
  Vec3 c[8];
  const double h = 0.8;
  for (int i = 0; i < 8; ++i) {
    const Vec3 p(0.5 + ((i & 1) ? h : -h), 0.5 + ((i & 2) ? h : -h), (i & 4) ? 1.0 : 0.6);
    c[i] = rot_z(p, 0.5, 0.5, 25.0 * M_PI / 180.0);
  }
  b.add_hexahedron(o, c, "box");
  return b.build();
}

struct MeshedScene {
  Scene scene;
  std::unique_ptr<RayTracer> tracer;
  DiscontinuityMesh dm;
  MeshingStats mesh_stats;
};

inline std::unique_ptr<MeshedScene> mesh_it(Scene scene, const MeshingOptions& o) {
  auto m = std::make_unique<MeshedScene>();
  m->scene = std::move(scene);
  m->tracer = std::make_unique<RayTracer>(m->scene);
  m->dm = build_discontinuity_mesh(m->scene, o, &m->mesh_stats);
  return m;
}

inline std::unique_ptr<MeshedScene> mesh_it(Scene scene) {
  MeshingOptions o;
  o.threads = 1;
  return mesh_it(std::move(scene), o);
}

// The verifier run on per-face explicit backprojections: the mesh's completeness alone, without
// the incremental update rules.
inline VerifyReport verify_explicit(MeshedScene& m) {
  const MeshBackprojections bps = compute_backprojections(m.dm, *m.tracer, BpMethod::Explicit, 1, nullptr);
  VerifyOptions vo;
  vo.points_per_face = 4;
  vo.threads = 1;
  return verify_backprojections(m.dm, bps, *m.tracer, vo);
}

}  // namespace penumbra::testing

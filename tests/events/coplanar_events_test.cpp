// Degenerate visual events of coplanar edges (paper §3.2.2, §3.3; NOTES §2): where two scene
// edges lie in one plane (parallel, or with crossing lines) and the plane cuts the light, seen
// from a point P of the plane both edges project onto one line, so where the visible region's
// boundary runs along it, it passes from one edge to the other as P crosses the plane. There is
// no proper EV wedge or EEE quadric: the surface is a part of the plane. Hand-built scenes with
// such planes; the oracle is the explicit backprojection (the verifier, per-face explicit lists).
#include <gtest/gtest.h>

#include "../backprojection/face_bp_support.h"
#include "events/eee_surfaces.h"

namespace penumbra {
namespace {

std::unique_ptr<testing::MeshedScene> mesh_all(Scene scene) {
  MeshingOptions o;  // the CLI's --events all
  o.threads = 1;
  o.nonemitter_ev = o.eeee = o.eee = true;
  return testing::mesh_it(std::move(scene), o);
}

std::string incomplete(const VerifyReport& r) {
  std::string s;
  for (const IncompleteFace& f : r.incomplete)
    s += "\n  receiver " + std::to_string(f.polygon) + " face " + std::to_string(f.face) + ": " + f.likely_missing +
         "\n    stored:   " + f.stored + "\n    explicit: " + f.expected;
  return s;
}

// A slab (a desk top) and a drawer box below it whose front faces lie in one plane y = 0.5, which
// cuts the light: the rays of that plane from the light pass the slab's front face and the
// drawer's before they reach the floor. Seen from just in front of the plane they pass in front
// of both boxes; from just behind, into the drawer: the events on the floor under the drawer are
// seen from one side only.
Scene coplanar_fronts_scene() {
  SceneBuilder b = testing::floor_and_square_light("test:coplanar-fronts");
  b.add_box(b.add_object("slab", RGB::Constant(0.5), false), Vec3(-0.2, 0.5, 0.95), Vec3(1.2, 1.2, 1.0), "slab");
  b.add_box(b.add_object("drawer", RGB::Constant(0.5), false), Vec3(0.25, 0.5, 0.3), Vec3(0.6, 0.56, 0.55), "drawer");
  return b.build();
}

// A slab and two small bars (drawer handles) in front of its front face, one above the other:
// each bar's front edges are parallel to the slab's, in planes that are no face's and cut the
// light, and the upper bar occludes part of the lower one's planes.
Scene parallel_edges_scene() {
  SceneBuilder b = testing::floor_and_square_light("test:parallel-edges");
  b.add_box(b.add_object("slab", RGB::Constant(0.5), false), Vec3(-0.2, 0.5, 0.95), Vec3(1.2, 1.2, 1.0), "slab");
  b.add_box(b.add_object("lower", RGB::Constant(0.5), false), Vec3(0.3, 0.46, 0.3), Vec3(0.4, 0.48, 0.32), "lower");
  b.add_box(b.add_object("upper", RGB::Constant(0.5), false), Vec3(0.3, 0.46, 0.6), Vec3(0.4, 0.48, 0.62), "upper");
  return b.build();
}

TEST(CoplanarEvents, CoplanarFrontFacesComplete) {
  const auto m = mesh_all(coplanar_fronts_scene());
  // A floor edge on the plane y = 0.5 under the drawer (seen from in front of the plane only).
  const ReceiverRecord* floor = m->dm.find(0, 0);
  ASSERT_NE(floor, nullptr);
  bool found = false;
  for (int ei = 0; ei < floor->mesh->num_edges(); ++ei) {
    const Vec3 x = floor->mesh->frame().to_3d(floor->mesh->curve(floor->mesh->halfedge(EdgeHandle(ei))).point_at(0.5));
    if (std::abs(x.y() - 0.5) < 1e-9 && x.x() > 0.3 && x.x() < 0.55) found = true;
  }
  EXPECT_TRUE(found) << "no floor edge on the plane y = 0.5 under the drawer";
  const VerifyReport r = testing::verify_explicit(*m);
  EXPECT_TRUE(r.pass()) << r.faces_complete << " / " << r.faces_checked << incomplete(r);
}

// Does x lie on a ray from the point where emitter edge E crosses the plane of e1 and e2, through
// both edges (independent of the fan's construction: the line from that point through x, met with
// each edge's line in the plane)?
bool on_coplanar_fan(const Scene& scene, const Emitter& em, int E, EdgeId e1, EdgeId e2, const Vec3& x, double tol) {
  auto seg = [&](EdgeId e) { return std::pair{scene.vertices[scene.edges[e].v0], scene.vertices[scene.edges[e].v1]}; };
  const auto [a1, b1] = seg(e1);
  const auto [a2, b2] = seg(e2);
  Vec3 n = (b1 - a1).cross(b2 - a2);
  if (n.norm() < 1e-12) n = (b1 - a1).cross(a2 - a1);
  n.normalize();
  if (std::abs(n.dot(x - a1)) > tol) return false;
  const Vec3 s = em.vertices[E], t = em.vertices[(E + 1) % em.vertices.size()];
  const double hs = n.dot(s - a1), ht = n.dot(t - a1);
  if (hs * ht > 0) return false;
  const Vec3 X = s + (t - s) * (hs / (hs - ht));
  auto crosses = [&](const Vec3& a, const Vec3& b) {  // the line X..x meets segment a..b inside
    const Vec3 r = x - X, d = b - a;
    const double den = r.cross(d).dot(n);
    if (std::abs(den) < 1e-15) return false;
    const double u = (a - X).cross(r).dot(n) / den;    // along the edge
    const double lam = (a - X).cross(d).dot(n) / den;  // along X..x
    return u > -1e-9 && u < 1 + 1e-9 && lam > 0 && lam < 1;
  };
  return crosses(a1, b1) && crosses(a2, b2);
}

TEST(CoplanarEvents, ParallelEdgesInNoFacePlaneComplete) {
  const auto m = mesh_all(parallel_edges_scene());
  EXPECT_GT(m->mesh_stats.eee.eeee_coplanar_wedges, 0);
  // Every mesh edge made by a coplanar-pair fan lies on it.
  int checked = 0;
  for (const ReceiverRecord& rec : m->dm.receivers())
    for (int ei = 0; ei < rec.mesh->num_edges(); ++ei)
      for (const Generator& g : rec.mesh->generators(EdgeHandle(ei))) {
        if (g.type != SurfaceType::EeEE) continue;
        const Vec3 x = rec.mesh->frame().to_3d(rec.mesh->curve(rec.mesh->halfedge(EdgeHandle(ei))).point_at(0.5));
        const Vec3 d1 = m->scene.vertices[m->scene.edges[g.ids[1]].v1] - m->scene.vertices[m->scene.edges[g.ids[1]].v0];
        const Vec3 d2 = m->scene.vertices[m->scene.edges[g.ids[2]].v1] - m->scene.vertices[m->scene.edges[g.ids[2]].v0];
        if (d1.cross(d2).norm() > 1e-9 * d1.norm() * d2.norm()) continue;  // a quadric's conic
        EXPECT_TRUE(on_coplanar_fan(m->scene, m->scene.emitters[rec.emitter], g.ids[0], g.ids[1], g.ids[2], x, 1e-9))
            << "E" << g.ids[0] << " e" << g.ids[1] << " e" << g.ids[2];
        ++checked;
      }
  EXPECT_GT(checked, 0);
  const VerifyReport r = testing::verify_explicit(*m);
  EXPECT_TRUE(r.pass()) << r.faces_complete << " / " << r.faces_checked << incomplete(r);
}

}  // namespace
}  // namespace penumbra

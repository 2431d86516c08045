// Explicit backprojection (backprojection/explicit.h): hand-built cases whose instance is known
// by construction (hole, corner, overlapping blockers, blockers touching or crossing the emitter
// plane) and degenerate ones (blocker edge through emitter vertices, coplanar and touching
// blockers, P on a shadow boundary), then irradiance against seeded Monte Carlo, concurrency,
// and a timing print.
//
// Common set-up: emitter [0,2]^2 at z = 4 facing down, so V0 = (0,0), V1 = (0,2), V2 = (2,2),
// V3 = (2,0) and emitter edge Ei joins Vi and Vi+1; the point P = (1,1,0) on a floor (which
// contains P and so is not a blocker). A blocker at height z projects through P with scale
// 4/z about (1,1): at z = 2, x' = 2x - 1.
#include <gtest/gtest.h>

#include <random>

#include <tbb/parallel_for.h>

#include "accel/ray_tracer.h"
#include "backprojection/explicit.h"
#include "geometry/irradiance.h"
#include "geometry/polygon.h"
#include "scene/builtin.h"
#include "scene_fixtures.h"

namespace penumbra {
namespace {

using testing::edge_between;
using testing::rect_z;
using E = BpElement;

const Vec3 kP(1, 1, 0);

struct Fixture {
  SceneBuilder b{"test:explicit"};
  Fixture() {
    const ObjectId floor = b.add_object("floor", RGB::Constant(0.5), false);
    b.add_polygon(floor, rect_z(-6, 6, -6, 6, 0, false), "floor");
    b.add_emitter("light", rect_z(0, 2, 0, 2, 4, true), RGB::Constant(3), "light");
  }
  // Horizontal quad at height z (one object per call unless `object` is given).
  ObjectId quad(double x0, double x1, double y0, double y1, double z, ObjectId object = -1) {
    if (object < 0) object = b.add_object("q" + std::to_string(n_++), RGB::Constant(0.5), true);
    b.add_polygon(object, rect_z(x0, x1, y0, y1, z, false), "quad");
    return object;
  }
  int n_ = 0;
};

// An instance from element lists (positions unused by signatures).
BpLoop loop(std::initializer_list<BpElement> els) {
  BpLoop l;
  for (const BpElement& e : els) l.vertices.push_back({Vec3::Zero(), e});
  return l;
}
BackprojectionInstance make(std::vector<BpPolygon> polys) {
  BackprojectionInstance i;
  i.emitter = 0;
  i.polygons = std::move(polys);
  return i;
}
const BpLoop kEmitterLoop =
    loop({E::emitter_vertex(0), E::emitter_vertex(1), E::emitter_vertex(2), E::emitter_vertex(3)});

struct Bp {
  Scene scene;
  std::unique_ptr<RayTracer> rt;
  std::unique_ptr<ExplicitBackprojector> bp;
  explicit Bp(Scene s) : scene(std::move(s)) {
    rt = std::make_unique<RayTracer>(scene);
    bp = std::make_unique<ExplicitBackprojector>(scene, *rt);
  }
  BackprojectionInstance at(const Vec3& P) const { return bp->compute(0, P); }
  EdgeId e(const Vec3& a, const Vec3& b) const {
    const EdgeId id = edge_between(scene, a, b);
    EXPECT_GE(id, 0) << "no edge " << a.transpose() << " - " << b.transpose();
    return id;
  }
};

void expect_signature(const BackprojectionInstance& got, const BackprojectionInstance& want, const Scene& s) {
  EXPECT_EQ(got.signature(), want.signature()) << describe(got, s);
  EXPECT_TRUE(same_combinatorics(got, want));
  EXPECT_EQ(validate(got, s, kP), "") << describe(got, s);
}

double factor(const std::vector<Vec3>& poly) { return polygon_irradiance_factor(poly, kP, Vec3::UnitZ()); }

TEST(ExplicitBackprojection, UnoccludedIsFullEmitter) {
  Fixture f;
  f.quad(5, 5.5, 5, 5.5, 2);  // far away
  Bp r(f.b.build());
  const auto inst = r.at(kP);
  EXPECT_TRUE(inst.full(r.scene.emitters[0]));
  expect_signature(inst, make({{kEmitterLoop, {}}}), r.scene);
  EXPECT_EQ(inst.signature(), "emitter 0: {(V0 V1 V2 V3)}");
  // Behind the emitter or on its plane: empty.
  EXPECT_TRUE(r.at(Vec3(1, 1, 5)).empty());
  EXPECT_TRUE(r.at(Vec3(1, 1, 4)).empty());
  EXPECT_EQ(r.at(Vec3(1, 1, 5)).signature(), "emitter 0: empty");
}

TEST(ExplicitBackprojection, BlockerInsideProjectionMakesAHole) {
  Fixture f;
  f.quad(0.8, 1.2, 0.8, 1.2, 2);
  Bp r(f.b.build());
  const Vec3 c0(0.8, 0.8, 2), c1(1.2, 0.8, 2), c2(1.2, 1.2, 2), c3(0.8, 1.2, 2);
  const EdgeId a = r.e(c0, c1), b = r.e(c1, c2), c = r.e(c2, c3), d = r.e(c3, c0);
  // Hole clockwise about the emitter normal -z, i.e. counter-clockwise seen from above.
  const auto want = make({{kEmitterLoop,
                           {loop({E::scene_edge_scene_edge(d, a), E::scene_edge_scene_edge(a, b),
                                  E::scene_edge_scene_edge(b, c), E::scene_edge_scene_edge(c, d)})}}});
  const auto inst = r.at(kP);
  expect_signature(inst, want, r.scene);
  ASSERT_EQ(inst.polygons.size(), 1u);
  ASSERT_EQ(inst.polygons[0].holes.size(), 1u);
  // Positions: the projected square [0.6, 1.4]^2 on z = 4, clockwise about -z.
  const auto& hv = inst.polygons[0].holes[0].vertices;
  std::vector<Vec3> hole;
  for (const auto& v : hv) {
    hole.push_back(v.position);
    EXPECT_NEAR(v.position.z(), 4, 1e-15);
    EXPECT_NEAR(std::abs(v.position.x() - 1), 0.4, 1e-15);
    EXPECT_NEAR(std::abs(v.position.y() - 1), 0.4, 1e-15);
  }
  EXPECT_GT(newell_vector(hole).z(), 0);  // clockwise about the emitter normal -z
  const Emitter& em = r.scene.emitters[0];
  const double want_E = 3 * (factor(em.vertices) - factor(rect_z(0.6, 1.4, 0.6, 1.4, 4, true)));
  EXPECT_NEAR(irradiance(inst, em, kP, Vec3::UnitZ())[0], want_E, 1e-12);
  EXPECT_FALSE(inst.full(em));
  EXPECT_FALSE(inst.empty());
}

TEST(ExplicitBackprojection, BlockerCoveringOneCornerGivesType2Vertices) {
  Fixture f;
  f.quad(-1, 0.75, -1, 0.75, 2);  // projects to [-3, 0.5]^2: covers V0
  Bp r(f.b.build());
  const EdgeId eX = r.e(Vec3(0.75, -1, 2), Vec3(0.75, 0.75, 2));  // projects to x = 0.5
  const EdgeId eY = r.e(Vec3(0.75, 0.75, 2), Vec3(-1, 0.75, 2));  // projects to y = 0.5
  const auto want =
      make({{loop({E::emitter_edge_scene_edge(0, eY), E::emitter_vertex(1), E::emitter_vertex(2), E::emitter_vertex(3),
                   E::emitter_edge_scene_edge(3, eX), E::scene_edge_scene_edge(eX, eY)}),
             {}}});
  const auto inst = r.at(kP);
  expect_signature(inst, want, r.scene);
  const double want_E = 3 * (factor(rect_z(0, 2, 0, 2, 4, true)) - factor(rect_z(0, 0.5, 0, 0.5, 4, true)));
  EXPECT_NEAR(irradiance(inst, r.scene.emitters[0], kP, Vec3::UnitZ())[0], want_E, 1e-12);
  // Type-2 vertex positions: on the emitter edges.
  int type2 = 0;
  for (const auto& v : inst.polygons[0].outer.vertices)
    if (v.element.type == E::Type::EmitterEdgeSceneEdge) {
      ++type2;
      EXPECT_TRUE((v.position - Vec3(0, 0.5, 4)).norm() < 1e-15 || (v.position - Vec3(0.5, 0, 4)).norm() < 1e-15);
    }
  EXPECT_EQ(type2, 2);
}

TEST(ExplicitBackprojection, TwoOverlappingBlockersGiveType3Crossings) {
  Fixture f;
  f.quad(0.7, 1.1, 0.7, 1.1, 2);          // -> [0.4, 1.2]^2
  f.quad(1.025, 1.125, 1.025, 1.125, 1);  // scale 4 -> [1.1, 1.5]^2
  Bp r(f.b.build());
  auto q1 = [](double x, double y) { return Vec3(x, y, 2); };
  auto q2 = [](double x, double y) { return Vec3(x, y, 1); };
  const EdgeId l1 = r.e(q1(0.7, 1.1), q1(0.7, 0.7)), b1 = r.e(q1(0.7, 0.7), q1(1.1, 0.7));
  const EdgeId r1 = r.e(q1(1.1, 0.7), q1(1.1, 1.1)), t1 = r.e(q1(1.1, 1.1), q1(0.7, 1.1));
  const EdgeId l2 = r.e(q2(1.025, 1.125), q2(1.025, 1.025)), b2 = r.e(q2(1.025, 1.025), q2(1.125, 1.025));
  const EdgeId r2 = r.e(q2(1.125, 1.025), q2(1.125, 1.125)), t2 = r.e(q2(1.125, 1.125), q2(1.025, 1.125));
  const auto hole =
      loop({E::scene_edge_scene_edge(l1, b1), E::scene_edge_scene_edge(b1, r1), E::scene_edge_scene_edge(r1, b2),
            E::scene_edge_scene_edge(b2, r2), E::scene_edge_scene_edge(r2, t2), E::scene_edge_scene_edge(t2, l2),
            E::scene_edge_scene_edge(l2, t1), E::scene_edge_scene_edge(t1, l1)});
  expect_signature(r.at(kP), make({{kEmitterLoop, {hole}}}), r.scene);
}

TEST(ExplicitBackprojection, BlockerTouchingTheEmitterPlane) {
  // A wall x = 1.5 from z = 0.5 up to the emitter plane z = 4: its top edge lies on the plane and
  // is the scene edge that bounds the visible part [0, 1.5] x [0, 2].
  Fixture f;
  const ObjectId w = f.b.add_object("wall", RGB::Constant(0.5), true);
  f.b.add_polygon(w, {{1.5, -1, 0.5}, {1.5, 3, 0.5}, {1.5, 3, 4}, {1.5, -1, 4}}, "wall");
  Bp r(f.b.build());
  const EdgeId top = r.e(Vec3(1.5, 3, 4), Vec3(1.5, -1, 4));
  const auto want = make({{loop({E::emitter_vertex(0), E::emitter_vertex(1), E::emitter_edge_scene_edge(1, top),
                                 E::emitter_edge_scene_edge(3, top)}),
                           {}}});
  const auto inst = r.at(kP);
  expect_signature(inst, want, r.scene);
  EXPECT_NEAR(irradiance(inst, r.scene.emitters[0], kP, Vec3::UnitZ())[0], 3 * factor(rect_z(0, 1.5, 0, 2, 4, true)),
              1e-12);
}

TEST(ExplicitBackprojection, BlockerCrossingTheEmitterPlaneIsCutByItsTrace) {
  // The same wall continued to z = 5: the part behind the emitter plane cannot block; the
  // boundary is the trace of the wall's plane on the emitter plane, labelled t<polygon>.
  Fixture f;
  const ObjectId w = f.b.add_object("wall", RGB::Constant(0.5), true);
  f.b.add_polygon(w, {{1.5, -1, 0.5}, {1.5, 3, 0.5}, {1.5, 3, 5}, {1.5, -1, 5}}, "wall");
  Bp r(f.b.build());
  const PolygonId wall = r.scene.objects[w].polygons.at(0);
  const int t = plane_trace_id(wall);
  const auto want = make({{loop({E::emitter_vertex(0), E::emitter_vertex(1), E::emitter_edge_scene_edge(1, t),
                                 E::emitter_edge_scene_edge(3, t)}),
                           {}}});
  const auto inst = r.at(kP);
  expect_signature(inst, want, r.scene);
  EXPECT_NE(inst.signature().find("E1|t" + std::to_string(wall)), std::string::npos);
  EXPECT_NEAR(irradiance(inst, r.scene.emitters[0], kP, Vec3::UnitZ())[0], 3 * factor(rect_z(0, 1.5, 0, 2, 4, true)),
              1e-12);
}

TEST(ExplicitBackprojection, DegenerateBlockerEdgeThroughEmitterVertices) {
  // A triangle whose edge projects onto x + y = 2, exactly through V1 and V3.
  Fixture f;
  const ObjectId o = f.b.add_object("tri", RGB::Constant(0.5), true);
  f.b.add_polygon(o, {{2.5, -0.5, 2}, {3, 3, 2}, {-0.5, 2.5, 2}}, "tri");
  Bp r(f.b.build());
  const EdgeId d = r.e(Vec3(2.5, -0.5, 2), Vec3(-0.5, 2.5, 2));
  const auto want =
      make({{loop({E::emitter_vertex(0), E::emitter_edge_scene_edge(0, d), E::emitter_edge_scene_edge(3, d)}), {}}});
  const auto inst = r.at(kP);
  expect_signature(inst, want, r.scene);
  EXPECT_NEAR(irradiance(inst, r.scene.emitters[0], kP, Vec3::UnitZ())[0],
              3 * factor({{0, 0, 4}, {0, 2, 4}, {2, 0, 4}}), 1e-12);
}

TEST(ExplicitBackprojection, DegenerateCoplanarOverlappingBlockers) {
  // Two overlapping quads in one plane (different objects): the union's bottom and top lines
  // are each made of two collinear scene edges; each corner is labelled with the edges that
  // pass through it (those of the quad it is a corner of).
  Fixture f;
  f.quad(0.7, 1.0, 0.7, 1.1, 2);
  f.quad(0.9, 1.2, 0.7, 1.1, 2);
  Bp r(f.b.build());
  auto p = [](double x, double y) { return Vec3(x, y, 2); };
  const EdgeId l1 = r.e(p(0.7, 0.7), p(0.7, 1.1)), r2 = r.e(p(1.2, 0.7), p(1.2, 1.1));
  const EdgeId b1 = r.e(p(0.7, 0.7), p(1.0, 0.7)), b2 = r.e(p(0.9, 0.7), p(1.2, 0.7));
  const EdgeId t1 = r.e(p(0.7, 1.1), p(1.0, 1.1)), t2 = r.e(p(0.9, 1.1), p(1.2, 1.1));
  const auto hole = loop({E::scene_edge_scene_edge(l1, b1), E::scene_edge_scene_edge(b2, r2),
                          E::scene_edge_scene_edge(r2, t2), E::scene_edge_scene_edge(t1, l1)});
  const auto inst = r.at(kP);
  expect_signature(inst, make({{kEmitterLoop, {hole}}}), r.scene);
  EXPECT_NEAR(irradiance(inst, r.scene.emitters[0], kP, Vec3::UnitZ())[0],
              3 * (factor(rect_z(0, 2, 0, 2, 4, true)) - factor(rect_z(0.4, 1.4, 0.4, 1.2, 4, true))), 1e-12);
}

TEST(ExplicitBackprojection, DegenerateCollinearOverlappingEdgesUseSmallestId) {
  // Two coplanar quads whose bottom edges overlap and both reach the left corner: the corner's
  // line is ambiguous, and the smaller EdgeId labels it.
  Fixture f;
  f.quad(0.7, 1.0, 0.7, 1.1, 2);
  f.quad(0.7, 1.2, 0.7, 0.9, 2);
  Bp r(f.b.build());
  auto p = [](double x, double y) { return Vec3(x, y, 2); };
  const EdgeId l1 = r.e(p(0.7, 0.7), p(0.7, 1.1)), l2 = r.e(p(0.7, 0.7), p(0.7, 0.9));
  const EdgeId b1 = r.e(p(0.7, 0.7), p(1.0, 0.7)), b2 = r.e(p(0.7, 0.7), p(1.2, 0.7));
  const auto inst = r.at(kP);
  EXPECT_EQ(validate(inst, r.scene, kP), "") << describe(inst, r.scene);
  const std::string corner = to_string(E::scene_edge_scene_edge(std::min(l1, l2), std::min(b1, b2)));
  EXPECT_NE(inst.signature().find(corner), std::string::npos) << corner << " in " << inst.signature();
}

TEST(ExplicitBackprojection, DegenerateTouchingBlockersMerge) {
  // Two quads of one object sharing an edge (x = 1.0): the shared edge disappears in the union.
  Fixture f;
  const ObjectId o = f.quad(0.7, 1.0, 0.8, 1.2, 2);
  f.quad(1.0, 1.3, 0.8, 1.2, 2, o);
  // And a third, separate blocker touching the pair at one corner only.
  f.quad(1.3, 1.4, 1.2, 1.35, 2);
  Bp r(f.b.build());
  auto p = [](double x, double y) { return Vec3(x, y, 2); };
  const EdgeId shared = r.e(p(1.0, 0.8), p(1.0, 1.2));
  const EdgeId left = r.e(p(0.7, 0.8), p(0.7, 1.2)), right = r.e(p(1.3, 0.8), p(1.3, 1.2));
  const EdgeId b1 = r.e(p(0.7, 0.8), p(1.0, 0.8)), b2 = r.e(p(1.0, 0.8), p(1.3, 0.8));
  const EdgeId t1 = r.e(p(0.7, 1.2), p(1.0, 1.2)), t2 = r.e(p(1.0, 1.2), p(1.3, 1.2));
  const EdgeId l3 = r.e(p(1.3, 1.2), p(1.3, 1.35)), b3 = r.e(p(1.3, 1.2), p(1.4, 1.2));
  const EdgeId r3 = r.e(p(1.4, 1.2), p(1.4, 1.35)), t3 = r.e(p(1.4, 1.35), p(1.3, 1.35));
  const auto inst = r.at(kP);
  EXPECT_EQ(validate(inst, r.scene, kP), "") << describe(inst, r.scene);
  // The pair is one hole of 4 corners, the touching square another (CGAL keeps holes that
  // meet in a single point apart); the shared edge appears nowhere.
  const auto want = make({{kEmitterLoop,
                           {loop({E::scene_edge_scene_edge(left, b1), E::scene_edge_scene_edge(b2, right),
                                  E::scene_edge_scene_edge(right, t2), E::scene_edge_scene_edge(t1, left)}),
                            loop({E::scene_edge_scene_edge(l3, b3), E::scene_edge_scene_edge(b3, r3),
                                  E::scene_edge_scene_edge(r3, t3), E::scene_edge_scene_edge(t3, l3)})}}});
  expect_signature(inst, want, r.scene);
  EXPECT_EQ(inst.signature().find("e" + std::to_string(shared) + "|"), std::string::npos);
  EXPECT_EQ(inst.signature().find("|e" + std::to_string(shared)), std::string::npos);
  const double want_E = 3 * (factor(rect_z(0, 2, 0, 2, 4, true)) - factor(rect_z(0.4, 1.6, 0.6, 1.4, 4, true)) -
                             factor(rect_z(1.6, 1.8, 1.4, 1.7, 4, true)));
  EXPECT_NEAR(irradiance(inst, r.scene.emitters[0], kP, Vec3::UnitZ())[0], want_E, 1e-12);
}

TEST(ExplicitBackprojection, DegeneratePointOnShadowBoundary) {
  // A blocker whose projected left edge lies exactly on emitter edge E0 (P is on the plane of
  // E0 and that edge): a notch cut into E0, bounded by emitter-edge pieces.
  Fixture f;
  f.quad(0.5, 0.75, 0.75, 1.25, 2);  // -> [0, 0.5] x [0.5, 1.5]
  // And one whose projection touches the emitter from outside along E2 (x' = 2): no effect.
  f.quad(1.5, 2.0, 1.25, 1.5, 2);  // -> [2, 3] x [1.5, 2]
  Bp r(f.b.build());
  auto p = [](double x, double y) { return Vec3(x, y, 2); };
  const EdgeId bB = r.e(p(0.5, 0.75), p(0.75, 0.75)), bR = r.e(p(0.75, 0.75), p(0.75, 1.25));
  const EdgeId bT = r.e(p(0.75, 1.25), p(0.5, 1.25));
  const auto want =
      make({{loop({E::emitter_vertex(0), E::emitter_edge_scene_edge(0, bB), E::scene_edge_scene_edge(bB, bR),
                   E::scene_edge_scene_edge(bR, bT), E::emitter_edge_scene_edge(0, bT), E::emitter_vertex(1),
                   E::emitter_vertex(2), E::emitter_vertex(3)}),
             {}}});
  expect_signature(r.at(kP), want, r.scene);
}

TEST(ExplicitBackprojection, FullyCoveredIsEmptyAndCeilingAroundLightIsNotABlocker) {
  Fixture f;
  f.quad(-3, 3, -3, 3, 2);  // covers everything
  Bp r(f.b.build());
  EXPECT_TRUE(r.at(kP).empty());
  Fixture g;
  // A ceiling in the emitter plane (overlapping the emitter): on the plane, so not a blocker.
  g.quad(-3, 3, -3, 3, 4);
  Bp s(g.b.build());
  EXPECT_TRUE(s.at(kP).full(s.scene.emitters[0]));
}

// ---- Monte Carlo oracle on a hand-built scene ----

Scene mc_scene() {
  SceneBuilder b("test:mc");
  const ObjectId floor = b.add_object("floor", RGB::Constant(0.5), false);
  b.add_polygon(floor, rect_z(-2, 4, -2, 4, 0, false), "floor");
  const ObjectId box = b.add_object("box", RGB::Constant(0.5), false);
  b.add_box(box, Vec3(0.6, 0.5, 0), Vec3(1.3, 1.2, 0.8), "box");
  const ObjectId tilt = b.add_object("tilted", RGB::Constant(0.5), true);
  b.add_polygon(tilt, {{1.2, 1.4, 1.2}, {1.9, 1.5, 1.6}, {1.7, 2.1, 1.8}, {1.0, 2.0, 1.4}}, "tilted");
  // A non-convex (L-shaped) blocker.
  b.add_polygon(
      tilt, {{-0.4, 1.0, 1.7}, {0.3, 1.0, 1.7}, {0.3, 1.3, 1.7}, {0.0, 1.3, 1.7}, {0.0, 1.9, 1.7}, {-0.4, 1.9, 1.7}},
      "L");
  // A wall crossing the emitter plane near the light.
  const ObjectId wall = b.add_object("wall", RGB::Constant(0.5), true);
  b.add_polygon(wall, {{2.2, -1, 1.0}, {2.2, 3, 1.0}, {2.2, 3, 3.5}, {2.2, -1, 3.5}}, "wall");
  // A closed box through the emitter plane at the light's edge (its back faces alone would not
  // cast its shadow: it must not get the closed-object shortcut).
  const ObjectId post = b.add_object("post", RGB::Constant(0.5), false);
  b.add_box(post, Vec3(-0.3, 1.6, 2.5), Vec3(0.2, 2.4, 3.4), "post");
  b.add_emitter("light", rect_z(0, 2, 0, 2, 3, true), RGB(5, 4, 3), "light");
  return b.build();
}

struct McResult {
  double mean, se;
};

// Uniform area sampling of the (rectangular) emitter with RayTracer::occluded.
McResult monte_carlo(const RayTracer& rt, const Emitter& em, const Vec3& P, const Vec3& n, const Vec3& origin, int N,
                     std::mt19937_64& rng) {
  std::uniform_real_distribution<double> U(0, 1);
  const Vec3 o = em.vertices[0], a = em.vertices[1] - o, b = em.vertices[3] - o;
  const double area = a.cross(b).norm();
  double s = 0, s2 = 0;
  for (int k = 0; k < N; ++k) {
    const Vec3 x = o + U(rng) * a + U(rng) * b;
    const Vec3 d = x - P;
    const double r2 = d.squaredNorm(), r = std::sqrt(r2);
    const double c1 = n.dot(d) / r, c2 = em.normal.dot(-d) / r;
    double f = 0;
    if (c1 > 0 && c2 > 0 && !rt.occluded(origin, x - origin, 0, 1 - 1e-9)) f = em.radiance[0] * area * c1 * c2 / r2;
    s += f;
    s2 += f * f;
  }
  const double mean = s / N;
  return {mean, std::sqrt(std::max(0.0, s2 / N - mean * mean) / (N - 1))};
}

TEST(ExplicitBackprojection, IrradianceMatchesMonteCarlo) {
  const Scene s = mc_scene();
  RayTracer rt(s);
  ExplicitBackprojector bp(s, rt);
  const Emitter& em = s.emitters[0];
  std::mt19937_64 rng(20261213);
  std::uniform_real_distribution<double> U(0, 1);
  int tested = 0, penumbra = 0;
  for (int k = 0; k < 48; ++k) {
    Vec3 P, n, origin;
    if (k % 3 != 2) {  // on the floor (receiver polygon through P: not a blocker)
      P = Vec3(-1 + 3.5 * U(rng), -1 + 3.5 * U(rng), 0);
      n = Vec3::UnitZ();
      origin = rt.offset_ray_origin(P, n, n);
    } else {  // a free point with a random normal
      P = Vec3(-0.5 + 2.5 * U(rng), -0.5 + 2.5 * U(rng), 0.9 + 0.5 * U(rng));
      n = Vec3(U(rng) - 0.5, U(rng) - 0.5, 0.6).normalized();
      origin = P;
    }
    const BackprojectionInstance inst = bp.compute(0, P);
    EXPECT_EQ(validate(inst, s, P), "") << describe(inst, s);
    const double exact = irradiance(inst, em, P, n)[0];
    const McResult mc = monte_carlo(rt, em, P, n, origin, 20000, rng);
    EXPECT_LE(std::abs(exact - mc.mean), 4 * mc.se + 1e-9)
        << "P = " << P.transpose() << " exact " << exact << " mc " << mc.mean << " +- " << mc.se << "\n"
        << describe(inst, s);
    EXPECT_NEAR(bp.irradiance(P, n)[1], exact * 4.0 / 5.0, 1e-12);  // RGB radiance carried through
    ++tested;
    if (!inst.empty() && !inst.full(em)) ++penumbra;
  }
  EXPECT_EQ(tested, 48);
  EXPECT_GE(penumbra, 10);  // the oracle exercised real partial visibility
}

TEST(ExplicitBackprojection, ConcurrentComputeMatchesSerial) {
  const Scene s = mc_scene();
  RayTracer rt(s);
  ExplicitBackprojector bp(s, rt);
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> U(-1, 3);
  std::vector<Vec3> pts(300);
  for (auto& p : pts) p = Vec3(U(rng), U(rng), 0);
  std::vector<std::string> serial(pts.size()), parallel(pts.size());
  for (size_t k = 0; k < pts.size(); ++k) serial[k] = bp.compute(0, pts[k]).signature();
  tbb::parallel_for(size_t(0), pts.size(), [&](size_t k) { parallel[k] = bp.compute(0, pts[k]).signature(); });
  EXPECT_EQ(serial, parallel);
}

TEST(ExplicitBackprojection, InsideAClosedBoxIsUmbra) {
  Fixture f;
  const ObjectId box = f.b.add_object("box", RGB::Constant(0.5), false);
  f.b.add_box(box, Vec3(0.5, 0.5, 0.5), Vec3(1.5, 1.5, 1.5), "box");
  Bp r(f.b.build());
  EXPECT_TRUE(r.at(Vec3(1, 1, 1)).empty());
  EXPECT_TRUE(r.at(Vec3(0.7, 1.2, 0.6)).empty());
  // Below it, on the floor: umbra too.
  const auto below = r.at(kP);
  EXPECT_EQ(validate(below, r.scene, kP), "");
  EXPECT_TRUE(below.empty());  // the bottom face at z = 0.5 projects 8x: covers the light
}

TEST(ExplicitBackprojection, JsonAndDescribe) {
  Fixture f;
  f.quad(-1, 0.75, -1, 0.75, 2);
  Bp r(f.b.build());
  const auto inst = r.at(kP);
  const nlohmann::json j = to_json(inst);
  EXPECT_EQ(j["emitter"], 0);
  EXPECT_EQ(j["signature"], inst.signature());
  ASSERT_EQ(j["polygons"].size(), 1u);
  EXPECT_EQ(j["polygons"][0]["outer"].size(), 6u);
  EXPECT_EQ(j["polygons"][0]["holes"].size(), 0u);
  const auto& v0 = j["polygons"][0]["outer"][0];
  EXPECT_EQ(v0["position"].size(), 3u);
  EXPECT_TRUE(v0["element"].contains("type"));
  EXPECT_TRUE(v0["element"].contains("text"));
  const std::string d = describe(inst, r.scene);
  EXPECT_NE(d.find("signature: " + inst.signature()), std::string::npos) << d;
  EXPECT_NE(d.find("type 2: emitter edge"), std::string::npos) << d;
  EXPECT_NE(d.find("'light'"), std::string::npos) << d;
}

TEST(ExplicitBackprojection, LabelsAreGeometricallyConsistentOnRandomPoints) {
  // validate() checks each vertex's bp-element against geometry (on the emitter edge, on the
  // plane through P and the scene edge, inside its wedge), independently of how it was found.
  const Scene s = mc_scene();
  RayTracer rt(s);
  ExplicitBackprojector bp(s, rt);
  std::mt19937_64 rng(77);
  std::uniform_real_distribution<double> U(0, 1);
  int partial = 0;
  for (int k = 0; k < 400; ++k) {
    const Vec3 P(-1 + 4 * U(rng), -1 + 4 * U(rng), k % 2 ? 0.0 : 2.9 * U(rng));
    const auto inst = bp.compute(0, P);
    EXPECT_EQ(validate(inst, s, P), "") << "P = " << P.transpose() << "\n" << describe(inst, s);
    partial += !inst.empty() && !inst.full(s.emitters[0]);
  }
  EXPECT_GT(partial, 100);
}

TEST(ExplicitBackprojection, PointsOnEventSurfacesAreValidAndContinuous) {
  // P on the plane through an emitter vertex (or a point of an emitter edge) and a scene edge
  // (or vertex), beyond it: on an EV discontinuity surface. The instance must validate and the
  // irradiance, continuous in P, must barely change under a 1e-10 displacement.
  const Scene s = mc_scene();
  RayTracer rt(s);
  ExplicitBackprojector bp(s, rt);
  const Emitter& em = s.emitters[0];
  std::mt19937_64 rng(31);
  std::uniform_real_distribution<double> U(0, 1);
  int tested = 0;
  for (int k = 0; k < 300; ++k) {
    const Edge& e = s.edges[rng() % s.edges.size()];
    Vec3 v0 = s.vertices[e.v0], v1 = s.vertices[e.v1];
    const size_t i = rng() % em.vertices.size();
    Vec3 src = em.vertices[i];
    if (k % 2) {  // emitter edge x scene vertex
      src += U(rng) * (em.vertices[(i + 1) % em.vertices.size()] - src);
      v1 = v0;
    }
    const Vec3 q = v0 + U(rng) * (v1 - v0);
    const Vec3 P = src + (1.2 + 2 * U(rng)) * (q - src);
    if (em.normal.dot(P) - em.offset <= 0.05) continue;
    bool grazing = false;  // keep away from polygon planes (large but finite derivatives)
    for (const Polygon& poly : s.polygons)
      if (std::abs(poly.normal.dot(P) - poly.offset) < 0.02) grazing = true;
    if (grazing) continue;
    const Vec3 n = Vec3::UnitZ();
    const auto inst = bp.compute(0, P);
    EXPECT_EQ(validate(inst, s, P), "") << describe(inst, s);
    const double E0 = irradiance(inst, em, P, n)[0];
    const double Ef = irradiance_from_emitter(em, P, n)[0];
    for (int t = 0; t < 2; ++t) {
      const Vec3 d = 1e-10 * Vec3(U(rng) - 0.5, U(rng) - 0.5, U(rng) - 0.5);
      const double E1 = irradiance(bp.compute(0, P + d), em, P + d, n)[0];
      EXPECT_LE(std::abs(E1 - E0), 1e-6 * std::abs(Ef) + 1e-12) << "P = " << P.transpose() << "\n" << describe(inst, s);
    }
    ++tested;
  }
  EXPECT_GT(tested, 50);
}

TEST(ExplicitBackprojection, ValidOnBuiltinScenes) {
  // Every instance at camera-visible points and at free points of builtin:table and
  // builtin:cornell passes validate() (each bp-element checked against the geometry); the
  // irradiance never exceeds the unoccluded one.
  for (const char* name : {"table", "cornell"}) {
    const Scene s = make_builtin_scene(name);
    RayTracer rt(s);
    ExplicitBackprojector bp(s, rt);
    const Camera& c = s.cameras[0];
    const Vec3 f = (c.target - c.eye).normalized(), r = f.cross(c.up).normalized(), u = r.cross(f);
    const double th = std::tan(c.fov_deg * M_PI / 360);
    const Bounds3 box = s.bounds();
    std::mt19937_64 rng(8);
    std::uniform_real_distribution<double> U(0, 1);
    int partial = 0;
    for (int k = 0; k < 300; ++k) {
      Vec3 P, n;
      if (k % 3) {
        const Vec3 d = f + (2 * U(rng) - 1) * th * r + (2 * U(rng) - 1) * th * u;
        const Hit h = rt.intersect(c.eye, d, 0, 1e30);
        if (!h.hit) continue;
        P = h.point;
        n = h.normal.dot(d) > 0 ? Vec3(-h.normal) : h.normal;
      } else {
        P = box.lo + Vec3(U(rng), U(rng), U(rng)).cwiseProduct(box.diagonal());
        n = Vec3(U(rng) - 0.5, U(rng) - 0.5, U(rng) - 0.5).normalized();
      }
      for (EmitterId e = 0; e < static_cast<EmitterId>(s.emitters.size()); ++e) {
        const auto inst = bp.compute(e, P);
        EXPECT_EQ(validate(inst, s, P), "") << name << " P = " << P.transpose() << "\n" << describe(inst, s);
        const double E = irradiance(inst, s.emitters[e], P, n)[0];
        const double E0 = irradiance_from_emitter(s.emitters[e], P, n)[0];
        if (E0 >= 0) EXPECT_LE(E, E0 * (1 + 1e-9) + 1e-12) << name << " P = " << P.transpose();
        partial += !inst.empty() && !inst.full(s.emitters[e]);
      }
    }
    EXPECT_GT(partial, 10) << name;
  }
}

}  // namespace
}  // namespace penumbra

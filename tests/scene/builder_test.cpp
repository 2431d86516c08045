// SceneBuilder: welding, shared edges, planes and areas, validation errors and
// warnings, default cameras. Expected values are computed by hand, not by the builder.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <random>
#include <set>

#include "geometry/irradiance.h"
#include "geometry/polygon.h"
#include "scene/builder.h"
#include "scene/error.h"
#include "scene/validate.h"

namespace penumbra {
namespace {

const std::vector<Vec3> kLight = {{0, 0, 3}, {0, 1, 3}, {1, 1, 3}, {1, 0, 3}};  // faces down

std::vector<std::vector<Vec3>> cube_quads(const Vec3& lo, const Vec3& hi) {
  Vec3 c[8];
  for (int i = 0; i < 8; ++i) c[i] = Vec3(i & 1 ? hi.x() : lo.x(), i & 2 ? hi.y() : lo.y(), i & 4 ? hi.z() : lo.z());
  const int f[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  std::vector<std::vector<Vec3>> out;
  for (const auto& q : f) out.push_back({c[q[0]], c[q[1]], c[q[2]], c[q[3]]});
  return out;
}

SceneBuilder with_floor(const std::string& src = "test.json") {
  SceneBuilder b(src);
  const ObjectId floor = b.add_object("floor", RGB::Constant(0.5), false);
  b.add_polygon(floor, {{-5, -5, 0}, {5, -5, 0}, {5, 5, 0}, {-5, 5, 0}}, "");
  b.add_emitter("lamp", kLight, RGB::Constant(10), "");
  return b;
}

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) { return e.what(); }
  return "(no error)";
}

TEST(SceneBuilder, WeldsSeparateQuadsOfACube) {
  SceneBuilder b = with_floor();
  const ObjectId cube = b.add_object("cube", RGB::Constant(0.5), false);
  // Each quad with its own copies of the corners, perturbed far below the weld tolerance.
  int k = 0;
  for (auto q : cube_quads({1, 1, 1}, {2, 2, 2})) {
    for (Vec3& v : q) v += Vec3::Constant(1e-12 * (k++ % 3));
    b.add_polygon(cube, q, "");
  }
  const Scene s = b.build();
  const Object& o = s.objects[cube];
  ASSERT_EQ(o.polygons.size(), 6u);
  std::set<VertexId> verts;
  std::set<EdgeId> edges;
  for (PolygonId p : o.polygons) {
    for (VertexId v : s.polygons[p].vertices) verts.insert(v);
    for (EdgeId e : s.polygons[p].edges) edges.insert(e);
  }
  EXPECT_EQ(verts.size(), 8u);
  EXPECT_EQ(edges.size(), 12u);
  for (EdgeId e : edges) {
    EXPECT_EQ(s.edges[e].polygons.size(), 2u);
    EXPECT_LT(s.edges[e].v0, s.edges[e].v1);
    EXPECT_EQ(s.edges[e].object, cube);
  }
  // edges[i] joins vertices[i] and vertices[i+1].
  for (const Polygon& p : s.polygons)
    for (size_t i = 0; i < p.vertices.size(); ++i) {
      const Edge& e = s.edges[p.edges[i]];
      const VertexId a = p.vertices[i], c = p.vertices[(i + 1) % p.vertices.size()];
      EXPECT_EQ(std::min(a, c), e.v0);
      EXPECT_EQ(std::max(a, c), e.v1);
    }
  EXPECT_EQ(s.polygons.size(), 7u);  // floor + cube
  EXPECT_EQ(s.edges.size(), 4u + 12u);
}

TEST(SceneBuilder, DoesNotWeldAcrossObjects) {
  SceneBuilder b = with_floor();
  const ObjectId a = b.add_object("a", RGB::Constant(0.5), false), c = b.add_object("c", RGB::Constant(0.5), false);
  b.add_box(a, {0, 0, 0}, {1, 1, 1}, "");
  b.add_box(c, {1, 0, 0}, {2, 1, 1}, "");  // shares a face with a: a D0 contact
  const Scene s = b.build();
  std::set<VertexId> va, vc;
  for (PolygonId p : s.objects[a].polygons) va.insert(s.polygons[p].vertices.begin(), s.polygons[p].vertices.end());
  for (PolygonId p : s.objects[c].polygons) vc.insert(s.polygons[p].vertices.begin(), s.polygons[p].vertices.end());
  for (VertexId v : va) EXPECT_EQ(vc.count(v), 0u);
  for (const Edge& e : s.edges) EXPECT_LE(e.polygons.size(), 2u);
  for (const std::string& w : s.warnings) EXPECT_EQ(w.find("interpenetrate"), std::string::npos) << w;
}

TEST(SceneBuilder, PlaneAndAreaOfNonConvexPolygon) {
  SceneBuilder b("l.json");
  const ObjectId o = b.add_object("L", RGB::Constant(0.5), false);
  // An L of area 3 in the plane x = 2, counter-clockwise about +x.
  b.add_polygon(o, {{2, 0, 0}, {2, 2, 0}, {2, 2, 1}, {2, 1, 1}, {2, 1, 2}, {2, 0, 2}}, "");
  b.add_emitter("lamp", {{5, 0, 0}, {5, 0, 1}, {5, 1, 1}, {5, 1, 0}}, RGB(1, 2, 3), "");
  const Scene s = b.build();
  const Polygon& p = s.polygons[0];
  EXPECT_NEAR(p.area, 3.0, 1e-12);
  EXPECT_NEAR((p.normal - Vec3::UnitX()).norm(), 0, 1e-12);
  EXPECT_NEAR(p.offset, 2.0, 1e-12);
  const Emitter& e = s.emitters[0];
  EXPECT_NEAR((e.normal + Vec3::UnitX()).norm(), 0, 1e-12);
  EXPECT_NEAR(e.offset, -5.0, 1e-12);
  EXPECT_NEAR(e.area, 1.0, 1e-12);
  EXPECT_EQ(e.radiance[2], 3.0);
  EXPECT_TRUE(s.warnings.empty()) << s.warnings[0];
}

TEST(SceneBuilder, RepeatedVerticesDroppedWithWarning) {
  SceneBuilder b = with_floor();
  const ObjectId o = b.add_object("tri", RGB::Constant(0.5), false);
  b.add_polygon(o, {{0, 0, 1}, {1, 0, 1}, {1, 0, 1}, {0, 1, 1}, {0, 0, 1}}, "");
  const Scene s = b.build();
  EXPECT_EQ(s.polygons.back().vertices.size(), 3u);
  ASSERT_FALSE(s.warnings.empty());
  EXPECT_NE(s.warnings[0].find("repeat"), std::string::npos) << s.warnings[0];
  EXPECT_NE(s.warnings[0].find("test.json"), std::string::npos);
}

struct BadPolygon {
  const char* name;
  std::vector<Vec3> vertices;
  const char* message;
};

TEST(SceneBuilder, BadPolygonsGiveOneLineErrorsNamingSourceAndPlace) {
  const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  const std::vector<BadPolygon> cases = {
      {"nan", {{0, 0, 0}, {1, 0, 0}, {nan, 1, 0}}, "non-finite"},
      {"inf", {{0, 0, 0}, {inf, 0, 0}, {0, 1, 0}}, "non-finite"},
      {"two vertices", {{0, 0, 0}, {1, 0, 0}}, "fewer than 3 vertices"},
      {"repeats leave two", {{0, 0, 0}, {1, 0, 0}, {1, 0, 0}, {0, 0, 0}}, "fewer than 3 distinct"},
      {"collinear", {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}}, "zero area"},
      {"sliver", {{0, 0, 0}, {1, 0, 0}, {2, 1e-12, 0}}, "zero area"},
      {"one point", {{1, 1, 1}, {1, 1, 1}, {1, 1, 1}}, "zero area"},
      {"non-planar", {{0, 0, 0}, {1, 0, 0}, {1, 1, 0.01}, {0, 1, 0}}, "not planar"},
      {"bowtie", {{0, 0, 0}, {1, 1, 0}, {1, 0, 0}, {0, 1, 0}}, "self-intersecting"},
      {"crossing pentagram", {{0, 0, 0}, {2, 0, 0}, {0, 1, 0}, {1, -1, 0}, {2, 1, 0}}, "self-intersecting"},
      {"spike", {{0, 0, 0}, {2, 0, 0}, {2, 2, 0}, {1, 2, 0}, {1, 3, 0}, {1, 2, 0}, {0, 2, 0}}, "self-intersecting"},
      {"touching itself", {{0, 0, 0}, {4, 0, 0}, {4, 4, 0}, {2, 0, 0}, {0, 4, 0}}, "self-intersecting"},
  };
  for (const BadPolygon& c : cases) {
    SceneBuilder b("room.json");
    const ObjectId o = b.add_object("crate", RGB::Constant(0.5), false);
    b.add_polygon(o, {{0, 0, 5}, {1, 0, 5}, {1, 1, 5}}, "");  // polygon 0 is fine
    const std::string m = error_of([&] { b.add_polygon(o, c.vertices, ""); });
    EXPECT_EQ(m.rfind("room.json: object 'crate' polygon 1: ", 0), 0u) << c.name << ": " << m;
    EXPECT_NE(m.find(c.message), std::string::npos) << c.name << ": " << m;
    EXPECT_EQ(m.find('\n'), std::string::npos) << m;
    // The same polygon as an emitter is rejected too.
    const std::string me = error_of([&] { b.add_emitter("lamp", c.vertices, RGB::Constant(1), "emitters[0]"); });
    EXPECT_EQ(me.rfind("room.json: emitters[0]: ", 0), 0u) << c.name << ": " << me;
  }
}

TEST(SceneBuilder, EmitterRadianceValidated) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (const RGB& r :
       {RGB(0, 0, 0), RGB(-1, 1, 1), RGB(nan, 1, 1), RGB(1, 1, std::numeric_limits<double>::infinity())}) {
    SceneBuilder b("lights.json");
    const std::string m = error_of([&] { b.add_emitter("lamp", kLight, r, ""); });
    EXPECT_EQ(m.rfind("lights.json: emitter 'lamp': ", 0), 0u) << m;
    EXPECT_NE(m.find("radiance"), std::string::npos) << m;
  }
  SceneBuilder b("lights.json");
  b.add_emitter("red", kLight, RGB(5, 0, 0), "");  // coloured: zero channels are fine
}

TEST(SceneBuilder, EmptyScenesAreErrors) {
  {
    SceneBuilder b("empty.json");
    b.add_emitter("lamp", kLight, RGB::Constant(1), "");
    EXPECT_NE(error_of([&] { b.build(); }).find("empty.json: the scene has no polygons"), std::string::npos);
  }
  {
    SceneBuilder b("dark.json");
    const ObjectId o = b.add_object("floor", RGB::Constant(0.5), false);
    b.add_polygon(o, {{0, 0, 0}, {1, 0, 0}, {1, 1, 0}}, "");
    EXPECT_NE(error_of([&] { b.build(); }).find("dark.json: the scene has no emitters"), std::string::npos);
  }
}

TEST(SceneBuilder, EmitterFacingNothingIsSkippedWithAWarning) {
  {
    SceneBuilder b("up.json");
    const ObjectId o = b.add_object("floor", RGB::Constant(0.5), false);
    b.add_polygon(o, {{-5, -5, 0}, {5, -5, 0}, {5, 5, 0}, {-5, 5, 0}}, "");
    std::vector<Vec3> up(kLight.rbegin(), kLight.rend());  // faces +z, away from the floor
    b.add_emitter("lamp", up, RGB::Constant(1), "");
    b.add_emitter("lamp2", up, RGB::Constant(1), "");
    b.add_emitter("down", kLight, RGB::Constant(1), "");
    const Scene s = b.build();
    ASSERT_EQ(s.emitters.size(), 1u);
    EXPECT_EQ(s.emitters[0].name, "down");
    int n = 0;
    for (const std::string& w : s.warnings) n += w.find("emitter 'lamp' faces no receiver") != std::string::npos;
    EXPECT_EQ(n, 1);
    EXPECT_NE(s.warnings.back().find("2 emitter(s) skipped"), std::string::npos) << s.warnings.back();
  }
  {  // nothing left to light the scene: an error naming the first light
    SceneBuilder b("up.json");
    const ObjectId o = b.add_object("floor", RGB::Constant(0.5), false);
    b.add_polygon(o, {{-5, -5, 0}, {5, -5, 0}, {5, 5, 0}, {-5, 5, 0}}, "");
    std::vector<Vec3> up(kLight.rbegin(), kLight.rend());
    b.add_emitter("lamp", up, RGB::Constant(1), "");
    const std::string e = error_of([&] { b.build(); });
    EXPECT_NE(e.find("up.json: emitter 'lamp': faces no receiver"), std::string::npos) << e;
  }
}

// Faces as merge_coplanar_faces gets them from a file: corners of a unit grid at height z,
// counter-clockwise about -z (lights facing down).
std::vector<Vec3> down_square(double x, double y, double z) {
  return {{x, y, z}, {x, y + 1, z}, {x + 1, y + 1, z}, {x + 1, y, z}};
}

TEST(MergeCoplanarFaces, FanDiscSquareAndLShapeBecomeOnePolygon) {
  {  // an octagon fanned from vertex 0 into 6 triangles
    std::vector<Vec3> o;
    for (int i = 0; i < 8; ++i) o.emplace_back(std::cos(-M_PI * i / 4), std::sin(-M_PI * i / 4), 2.0);
    std::vector<std::vector<Vec3>> fan;
    for (int i = 1; i + 1 < 8; ++i) fan.push_back({o[0], o[i], o[i + 1]});
    const auto m = merge_coplanar_faces(fan, 1e-9);
    ASSERT_EQ(m.size(), 1u);
    EXPECT_EQ(m[0].vertices.size(), 8u);
    EXPECT_EQ(m[0].faces, (std::vector<int>{0, 1, 2, 3, 4, 5}));
    std::set<std::pair<double, double>> want, got;
    for (const Vec3& p : o) want.insert({p.x(), p.y()});
    for (const Vec3& p : m[0].vertices) got.insert({p.x(), p.y()});
    EXPECT_EQ(got, want);
  }
  {  // a square as two triangles, and an L of three squares (its collinear midpoints dropped)
    const auto q = down_square(0, 0, 1);
    const auto m = merge_coplanar_faces({{q[0], q[1], q[2]}, {q[0], q[2], q[3]}}, 1e-9);
    ASSERT_EQ(m.size(), 1u);
    EXPECT_EQ(m[0].vertices.size(), 4u);
    const auto l = merge_coplanar_faces({down_square(0, 0, 1), down_square(1, 0, 1), down_square(0, 1, 1)}, 1e-9);
    ASSERT_EQ(l.size(), 1u);
    EXPECT_EQ(l[0].vertices.size(), 6u);  // non-convex hexagon
  }
}

// A weld tolerance of zero (an emitter group whose faces span a single point gets 0 as its
// extent-relative tolerance) has no welding cells: bit-identical corners are still one vertex.
TEST(MergeCoplanarFaces, ZeroWeldToleranceWeldsIdenticalCornersOnly) {
  const auto q = down_square(0, 0, 1);
  const auto m = merge_coplanar_faces({{q[0], q[1], q[2]}, {q[0], q[2], q[3]}}, 0.0);
  ASSERT_EQ(m.size(), 1u);
  EXPECT_EQ(m[0].vertices.size(), 4u);
  const auto apart = merge_coplanar_faces({{q[0], q[1], q[2]}, {q[0] + Vec3(1e-300, 0, 0), q[2], q[3]}}, 0.0);
  EXPECT_EQ(apart.size(), 2u);  // a corner 1e-300 off is another vertex: the shared edge is gone
  const Vec3 p{0.5, 0.5, 1};
  EXPECT_NO_THROW(merge_coplanar_faces({{p, p, p}}, 0.0));  // collapsed to a point, as from a file
}

// 8 squares around a missing centre are one light with a hole: the outer square (its collinear
// midpoints dropped) turning like the faces, the hole the other way.
TEST(MergeCoplanarFaces, RingAroundAHoleBecomesOnePolygonWithAHole) {
  std::vector<std::vector<Vec3>> ring;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      if (i != 1 || j != 1) ring.push_back(down_square(i, j, 1));
  const auto m = merge_coplanar_faces(ring, 1e-9);
  ASSERT_EQ(m.size(), 1u);
  EXPECT_EQ(m[0].faces.size(), 8u);
  ASSERT_EQ(m[0].vertices.size(), 4u);
  ASSERT_EQ(m[0].holes.size(), 1u);
  ASSERT_EQ(m[0].holes[0].size(), 4u);
  const Vec3 down = -Vec3::UnitZ();
  EXPECT_NEAR(0.5 * newell_vector(m[0].vertices).dot(down), 9, 1e-12);   // counter-clockwise about -z
  EXPECT_NEAR(0.5 * newell_vector(m[0].holes[0]).dot(down), -1, 1e-12);  // clockwise
  for (const Vec3& p : m[0].holes[0]) EXPECT_TRUE(p.x() >= 1 && p.x() <= 2 && p.y() >= 1 && p.y() <= 2);
  // Loaded as an emitter: one light of area 8 whose Eq. 1 is the eight squares' summed.
  SceneBuilder b("ring.json");
  const ObjectId f = b.add_object("floor", RGB::Constant(0.5), false);
  b.add_polygon(f, {{-5, -5, 0}, {5, -5, 0}, {5, 5, 0}, {-5, 5, 0}}, "");
  b.add_emitter("ring", m[0].vertices, RGB::Constant(10), "", m[0].holes);
  const Scene s = b.build();
  ASSERT_EQ(s.emitters.size(), 1u);
  const Emitter& e = s.emitters[0];
  EXPECT_EQ(e.loops(), 2);
  EXPECT_NEAR(e.area, 8, 1e-12);
  EXPECT_EQ(e.next(3), 0);
  EXPECT_EQ(e.next(7), 4);
  EXPECT_EQ(e.prev(4), 7);
  std::mt19937 rng(2);
  std::uniform_real_distribution<double> U(-2, 4);
  for (int k = 0; k < 50; ++k) {
    const Vec3 P(U(rng), U(rng), 0.2 * (U(rng) + 2));
    double sum = 0;
    for (const auto& q : ring) sum += polygon_irradiance_factor(q, P, Vec3::UnitZ());
    EXPECT_NEAR(irradiance_from_emitter(e, P, Vec3::UnitZ())[0], 10 * sum, 1e-12 * (1 + 10 * sum)) << P.transpose();
  }
  // A hole outside the outer loop is a bad emitter.
  SceneBuilder bad("bad-hole.json");
  EXPECT_THROW(bad.add_emitter("x", m[0].vertices, RGB::Constant(1), "", {{{5, 5, 1}, {6, 5, 1}, {6, 6, 1}}}),
               InputError);
}

TEST(MergeCoplanarFaces, PinchesFoldsAndOppositeWindingsStayApart) {
  // Two squares touching at one corner.
  EXPECT_EQ(merge_coplanar_faces({down_square(0, 0, 1), down_square(1, 1, 1)}, 1e-9).size(), 2u);
  // Folded along the shared edge x = 1 (a light box's bottom and side).
  const std::vector<Vec3> side = {{1, 0, 1}, {1, 1, 1}, {1, 1, 2}, {1, 0, 2}};
  EXPECT_EQ(merge_coplanar_faces({down_square(0, 0, 1), side}, 1e-9).size(), 2u);
  // Same plane, opposite windings (one faces up): not one light.
  auto up = down_square(1, 0, 1);
  std::reverse(up.begin(), up.end());
  EXPECT_EQ(merge_coplanar_faces({down_square(0, 0, 1), up}, 1e-9).size(), 2u);
}

TEST(SceneBuilder, EmitterOnAReceiverWarns) {
  {
    SceneBuilder b("flush.json");
    const ObjectId o = b.add_object("ceiling", RGB::Constant(0.5), false);
    b.add_polygon(o, {{-5, -5, 3}, {-5, 5, 3}, {5, 5, 3}, {5, -5, 3}}, "");  // faces down
    const ObjectId f = b.add_object("floor", RGB::Constant(0.5), false);
    b.add_polygon(f, {{-5, -5, 0}, {5, -5, 0}, {5, 5, 0}, {-5, 5, 0}}, "");
    b.add_emitter("lamp", kLight, RGB::Constant(10), "");  // in the ceiling's plane, inside it
    const Scene s = b.build();
    ASSERT_EQ(s.warnings.size(), 1u);
    EXPECT_NE(s.warnings[0].find("emitter 'lamp' lies on polygon 0 of object 'ceiling'"), std::string::npos)
        << s.warnings[0];
  }
  {
    // A light in the opening of a ceiling (sharing its edges) is fine.
    SceneBuilder b("opening.json");
    const ObjectId o = b.add_object("ceiling", RGB::Constant(0.5), false);
    b.add_polygon(o, {{1, 0, 3}, {1, 1, 3}, {5, 1, 3}, {5, 0, 3}}, "");
    b.add_polygon(o, {{-5, 0, 3}, {-5, 1, 3}, {0, 1, 3}, {0, 0, 3}}, "");
    const ObjectId f = b.add_object("floor", RGB::Constant(0.5), false);
    b.add_polygon(f, {{-5, -5, 0}, {5, -5, 0}, {5, 5, 0}, {-5, 5, 0}}, "");
    b.add_emitter("lamp", kLight, RGB::Constant(10), "");
    EXPECT_TRUE(b.build().warnings.empty());
  }
}

TEST(SceneBuilder, InterpenetrationWarnsButTouchingDoesNot) {
  {
    SceneBuilder b = with_floor("sunk.json");
    const ObjectId c = b.add_object("crate", RGB::Constant(0.5), false);
    b.add_box(c, {0, 0, -0.5}, {1, 1, 0.5}, "");  // half under the floor
    const Scene s = b.build();
    ASSERT_EQ(s.warnings.size(), 1u);
    EXPECT_NE(s.warnings[0].find("'floor' and 'crate' interpenetrate"), std::string::npos) << s.warnings[0];
  }
  {
    SceneBuilder b = with_floor("resting.json");
    const ObjectId c = b.add_object("crate", RGB::Constant(0.5), false);
    b.add_box(c, {0, 0, 0}, {1, 1, 1}, "");  // resting on it
    const ObjectId d = b.add_object("lid", RGB::Constant(0.5), false);
    b.add_box(d, {0.25, 0.25, 1}, {0.75, 0.75, 1.2}, "");  // resting on the crate
    EXPECT_TRUE(b.build().warnings.empty());
  }
  {
    // A box buried inside another: no edge crosses a polygon, but its volume is inside.
    SceneBuilder b = with_floor("buried.json");
    const ObjectId c = b.add_object("crate", RGB::Constant(0.5), false);
    b.add_box(c, {0, 0, 0}, {2, 2, 2}, "");
    const ObjectId g = b.add_object("gem", RGB::Constant(0.5), false);
    b.add_box(g, {0.5, 0.5, 0.5}, {1, 1, 1}, "");
    const ObjectId t = b.add_object("touching-inside", RGB::Constant(0.5), false);
    b.add_box(t, {1.5, 1.5, 0}, {2, 2, 0.5}, "");  // in a corner of the crate, touching 3 faces
    const Scene s = b.build();
    std::string all;
    for (const std::string& w : s.warnings) all += w + "\n";
    EXPECT_NE(all.find("object 'gem' is (partly) inside the closed object 'crate'"), std::string::npos) << all;
    EXPECT_NE(all.find("object 'touching-inside' is (partly) inside the closed object 'crate'"), std::string::npos)
        << all;
    EXPECT_EQ(all.find("'floor'"), std::string::npos) << all;  // resting on the floor is fine
  }
  {
    // A thin plate piercing a box without any of the box's edges crossing the plate: found
    // through the plate's edges crossing the box's faces.
    SceneBuilder b = with_floor("pierced.json");
    const ObjectId c = b.add_object("crate", RGB::Constant(0.5), false);
    b.add_box(c, {0, 0, 0}, {1, 1, 1}, "");
    const ObjectId p = b.add_object("plate", RGB::Constant(0.5), false);
    b.add_polygon(p, {{-1, 0.5, 0.2}, {2, 0.5, 0.2}, {2, 0.5, 0.8}, {-1, 0.5, 0.8}}, "");
    const Scene s = b.build();
    ASSERT_EQ(s.warnings.size(), 1u);
    EXPECT_NE(s.warnings[0].find("interpenetrate"), std::string::npos);
  }
}

TEST(SceneBuilder, BoxIsClosedAndOutward) {
  SceneBuilder b = with_floor();
  const ObjectId c = b.add_object("crate", RGB::Constant(0.5), false);
  b.add_box(c, {1, 2, 3}, {2, 4, 7}, "");
  const Scene s = b.build();
  const Vec3 centre(1.5, 3, 5);
  double area = 0;
  for (PolygonId p : s.objects[c].polygons) {
    const Polygon& poly = s.polygons[p];
    EXPECT_GT(poly.normal.dot(s.vertex(poly, 0) - centre), 0);  // outward
    area += poly.area;
    for (EdgeId e : poly.edges) EXPECT_EQ(s.edges[e].polygons.size(), 2u);
  }
  EXPECT_NEAR(area, 2 * (1 * 2 + 1 * 4 + 2 * 4), 1e-12);
  SceneBuilder b2("flat.json");
  const ObjectId f = b2.add_object("flat", RGB::Constant(0.5), false);
  EXPECT_NE(error_of([&] {
              b2.add_box(f, {0, 0, 0}, {1, 0, 1}, "");
            }).find("flat.json: object 'flat' box: box min must be below max"),
            std::string::npos);
}

TEST(SceneBuilder, StableIdsInInputOrder) {
  auto make = [] {
    SceneBuilder b = with_floor();
    const ObjectId c = b.add_object("crate", RGB::Constant(0.5), false);
    b.add_box(c, {1, 1, 0}, {2, 2, 1}, "");
    return b.build();
  };
  const Scene a = make(), c = make();
  ASSERT_EQ(a.vertices.size(), c.vertices.size());
  for (size_t i = 0; i < a.vertices.size(); ++i) EXPECT_EQ(a.vertices[i], c.vertices[i]);
  ASSERT_EQ(a.edges.size(), c.edges.size());
  for (size_t i = 0; i < a.edges.size(); ++i) EXPECT_EQ(a.edges[i].polygons, c.edges[i].polygons);
  // Input order: the floor's vertices and edges come first.
  EXPECT_EQ(a.polygons[0].vertices, (std::vector<VertexId>{0, 1, 2, 3}));
  EXPECT_EQ(a.polygons[0].edges, (std::vector<EdgeId>{0, 1, 2, 3}));
  EXPECT_EQ(a.polygons[1].object, 1);
}

TEST(SceneBuilder, DefaultCameraOutsideOpenScenesInsideRooms) {
  {
    SceneBuilder b = with_floor();
    const Scene s = b.build();
    ASSERT_EQ(s.cameras.size(), 1u);
    const Camera& c = s.cameras[0];
    const Bounds3 bb = s.bounds();
    EXPECT_FALSE((c.eye.array() >= bb.lo.array()).all() && (c.eye.array() <= bb.hi.array()).all());
    EXPECT_EQ(c.up, Vec3::UnitZ());
    EXPECT_GT((c.target - c.eye).normalized().dot((bb.center() - c.eye).normalized()), 0.99);
  }
  {
    // A closed 4 x 3 x 2.5 room (6 inward quads) with a ceiling light.
    SceneBuilder b("room.json");
    const ObjectId r = b.add_object("room", RGB::Constant(0.5), false);
    for (auto q : cube_quads({0, 0, 0}, {4, 3, 2.5})) {
      std::reverse(q.begin(), q.end());
      b.add_polygon(r, q, "");
    }
    b.add_emitter("lamp", {{1, 1, 2.49}, {1, 2, 2.49}, {2, 2, 2.49}, {2, 1, 2.49}}, RGB::Constant(5), "");
    const Scene s = b.build();
    const Camera& c = s.cameras[0];
    EXPECT_TRUE((c.eye.array() > 0).all() && c.eye.x() < 4 && c.eye.y() < 3 && c.eye.z() < 2.5) << c.eye.transpose();
    EXPECT_LT(c.eye.x(), 0.5);  // near a wall, looking along the room's longer axis
    EXPECT_GT(c.target.x() - c.eye.x(), 1.0);
    EXPECT_TRUE(s.warnings.empty());
  }
}

TEST(SceneBuilder, WeldingCollapsesTinyPolygonsWithWarning) {
  SceneBuilder b = with_floor();
  const ObjectId o = b.add_object("dust", RGB::Constant(0.5), false);
  // Valid on its own (area relative to its own size), but below the weld tolerance of a 10 m scene.
  b.add_polygon(o, {{0, 0, 1}, {1e-9, 0, 1}, {0, 1e-9, 1}}, "");
  const Scene s = b.build();
  EXPECT_EQ(s.objects[o].polygons.size(), 0u);
  bool warned = false;
  for (const std::string& w : s.warnings) warned |= w.find("collapse") != std::string::npos;
  EXPECT_TRUE(warned);
}

}  // namespace
}  // namespace penumbra

namespace penumbra {
namespace {

TEST(SceneInvariants, HoldAfterBuildAndCatchCorruption) {
  SceneBuilder b("inv.json");
  const ObjectId floor = b.add_object("floor", RGB::Constant(0.5), false);
  b.add_polygon(floor, {{-5, -5, 0}, {5, -5, 0}, {5, 5, 0}, {-5, 5, 0}}, "");
  const ObjectId c = b.add_object("crate", RGB::Constant(0.5), false);
  b.add_box(c, {0, 0, 0}, {1, 1, 1}, "");
  b.add_emitter("lamp", {{0, 0, 3}, {0, 1, 3}, {1, 1, 3}, {1, 0, 3}}, RGB::Constant(1), "");
  const Scene good = b.build();
  EXPECT_TRUE(scene_invariant_violations(good).empty());
  Scene s = good;
  std::swap(s.edges[0].v0, s.edges[0].v1);
  EXPECT_FALSE(scene_invariant_violations(s).empty());
  s = good;
  s.polygons[2].normal = -s.polygons[2].normal;
  s.polygons[2].offset = -s.polygons[2].offset;
  EXPECT_FALSE(scene_invariant_violations(s).empty());
  s = good;
  s.edges[5].polygons.pop_back();
  EXPECT_FALSE(scene_invariant_violations(s).empty());
  s = good;
  s.vertices[3].z() += 0.5;  // a floor corner lifted off the floor's plane
  EXPECT_FALSE(scene_invariant_violations(s).empty());
}

}  // namespace
}  // namespace penumbra

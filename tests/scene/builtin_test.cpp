// Built-in scenes: counts near the paper's n, determinism, shared edges, closed
// furniture, no interpenetration, lights below the ceiling facing down, the simple scene's
// "no face plane cuts the light", the Cornell box's published geometry.
#include <gtest/gtest.h>

#include <cmath>
#include <map>

#include "io/scene_loader.h"
#include "scene/builder.h"
#include "scene/builtin.h"
#include "scene/validate.h"

namespace penumbra {
namespace {

struct Target {
  const char* name;
  int n;  // the paper's input polygon count (Tables 1 and 3); simple counts its light
};
const Target kTargets[] = {{"simple", 19},      {"table", 55},   {"desk", 187},
                           {"desk-chair", 331}, {"2desks", 349}, {"2desks-2chairs", 601}};

TEST(Builtin, CountsCloseToThePaper) {
  for (const Target& t : kTargets) {
    const Scene s = make_builtin_scene(t.name);
    const int n = static_cast<int>(s.polygons.size()) + (std::string(t.name) == "simple" ? 1 : 0);
    EXPECT_NEAR(n, t.n, 0.05 * t.n) << t.name;
    EXPECT_EQ(s.emitters.size(), 1u) << t.name;
  }
}

TEST(Builtin, EveryListedSceneLoadsCleanly) {
  for (const BuiltinInfo& info : builtin_scenes()) {
    const std::string name = info.name == "office-N" ? "office-3" : info.name;
    const Scene s = load_scene("builtin:" + name);
    EXPECT_EQ(s.source, "builtin:" + name);
    EXPECT_FALSE(info.description.empty());
    EXPECT_TRUE(s.warnings.empty()) << name << ": " << s.warnings[0];
    EXPECT_FALSE(s.cameras.empty());
    EXPECT_FALSE(s.emitters.empty());
    const auto violations = scene_invariant_violations(s);
    EXPECT_TRUE(violations.empty()) << name << ": " << violations[0];
    // Shared edges: every edge belongs to 1 or 2 polygons of its own object; edges of 1
    // polygon only where a surface is open (simple's floor, cornell's walls and blocks).
    int open = 0;
    for (const Edge& e : s.edges) {
      ASSERT_GE(e.polygons.size(), 1u);
      EXPECT_LE(e.polygons.size(), 2u) << name;
      for (PolygonId p : e.polygons) EXPECT_EQ(s.polygons[p].object, e.object);
      open += e.polygons.size() == 1;
    }
    if (name != "simple" && name != "cornell") EXPECT_EQ(open, 0) << name << ": rooms and furniture are closed";
    // The checker agrees there is no interpenetration (build() may skip it).
    EXPECT_TRUE(interpenetrating_objects(s, 1e-6 * s.bounds().extent()).empty()) << name;
  }
}

TEST(Builtin, Deterministic) {
  for (const char* name : {"simple", "table", "2desks-2chairs", "cornell", "office-5"}) {
    const Scene a = make_builtin_scene(name), b = make_builtin_scene(name);
    ASSERT_EQ(a.vertices.size(), b.vertices.size()) << name;
    for (size_t i = 0; i < a.vertices.size(); ++i) ASSERT_EQ(a.vertices[i], b.vertices[i]) << name;
    ASSERT_EQ(a.polygons.size(), b.polygons.size());
    for (size_t i = 0; i < a.polygons.size(); ++i) {
      ASSERT_EQ(a.polygons[i].vertices, b.polygons[i].vertices);
      ASSERT_EQ(a.polygons[i].edges, b.polygons[i].edges);
    }
    ASSERT_EQ(a.edges.size(), b.edges.size());
    for (size_t i = 0; i < a.edges.size(); ++i) ASSERT_EQ(a.edges[i].polygons, b.edges[i].polygons);
  }
}

// Lights of the z-up rooms: just below the ceiling, facing straight down, inside the room.
// Furniture rests on the floor (z = 0 is its lowest point) and stays inside the room.
TEST(Builtin, RoomsLightsAndFurniture) {
  for (const char* name : {"table", "desk", "desk-chair", "2desks", "2desks-2chairs", "office-6"}) {
    const Scene s = make_builtin_scene(name);
    const Bounds3 room = s.bounds();
    EXPECT_EQ(room.lo.z(), 0.0);
    for (const Emitter& e : s.emitters) {
      EXPECT_NEAR((e.normal + Vec3::UnitZ()).norm(), 0, 1e-12) << name;
      for (const Vec3& v : e.vertices) {
        EXPECT_LT(v.z(), room.hi.z()) << name;
        EXPECT_GT(v.z(), room.hi.z() - 0.05) << name;
        EXPECT_GT(v.x(), room.lo.x());
        EXPECT_LT(v.x(), room.hi.x());
      }
    }
    ASSERT_EQ(s.objects[0].name, "room");
    for (size_t o = 1; o < s.objects.size(); ++o) {
      Bounds3 b;
      for (PolygonId p : s.objects[o].polygons)
        for (VertexId v : s.polygons[p].vertices) b.extend(s.vertices[v]);
      EXPECT_GE(b.lo.z(), 0.0) << name << " " << s.objects[o].name;
      EXPECT_GT(b.lo.x(), room.lo.x());
      EXPECT_LT(b.hi.y(), room.hi.y());
    }
    // Legs, pedestals and casters touch the floor.
    int on_floor = 0;
    for (size_t o = 1; o < s.objects.size(); ++o) {
      double lo = 1e9;
      for (PolygonId p : s.objects[o].polygons)
        for (VertexId v : s.polygons[p].vertices) lo = std::min(lo, s.vertices[v].z());
      on_floor += std::abs(lo) < 1e-12;
    }
    EXPECT_GE(on_floor, 2) << name;
    // Non-axis-aligned edges occur (slanted parts).
    int slanted = 0;
    for (const Edge& e : s.edges) {
      const Vec3 d = (s.vertices[e.v1] - s.vertices[e.v0]).normalized().cwiseAbs();
      slanted += d.maxCoeff() < 1 - 1e-9;
    }
    EXPECT_GT(slanted, 4) << name;
  }
}

TEST(Builtin, SimpleSceneHasNoFacePlaneCuttingTheLight) {
  const Scene s = make_builtin_scene("simple");
  ASSERT_EQ(s.emitters.size(), 1u);
  const Emitter& light = s.emitters[0];
  EXPECT_EQ(light.vertices.size(), 3u);  // triangular
  ASSERT_EQ(s.objects.size(), 2u);
  const Object& box = s.objects[1];
  EXPECT_EQ(box.polygons.size(), 6u);
  for (PolygonId p : box.polygons) {
    const Polygon& f = s.polygons[p];
    int pos = 0, neg = 0;
    for (const Vec3& v : light.vertices) {
      const double d = f.normal.dot(v) - f.offset;
      pos += d > 1e-6;
      neg += d < -1e-6;
    }
    EXPECT_TRUE(pos == 3 || neg == 3) << "face " << p;
  }
  // The box floats over the floor, and the light is above the box.
  double lo = 1e9, hi = -1e9;
  for (PolygonId p : box.polygons)
    for (VertexId v : s.polygons[p].vertices)
      lo = std::min(lo, s.vertices[v].z()), hi = std::max(hi, s.vertices[v].z());
  EXPECT_GT(lo, 0.5);
  EXPECT_GT(light.vertices[0].z(), hi);
  EXPECT_NEAR((light.normal + Vec3::UnitZ()).norm(), 0, 1e-12);
}

TEST(Builtin, CornellBoxPublishedGeometry) {
  const Scene s = make_builtin_scene("cornell");
  ASSERT_EQ(s.emitters.size(), 1u);
  const Emitter& l = s.emitters[0];
  EXPECT_NEAR(l.area, 130.0 * 105.0, 1e-9);
  EXPECT_NEAR((l.normal + Vec3::UnitY()).norm(), 0, 1e-12);
  for (const Vec3& v : l.vertices) {
    EXPECT_EQ(v.y(), 548.8);
    EXPECT_TRUE(v.x() == 213 || v.x() == 343);
    EXPECT_TRUE(v.z() == 227 || v.z() == 332);
  }
  const Camera& c = s.cameras[0];
  EXPECT_EQ(c.eye, Vec3(278, 273, -800));
  EXPECT_NEAR((c.target - c.eye).normalized().z(), 1, 1e-12);
  EXPECT_EQ(c.up, Vec3::UnitY());
  EXPECT_NEAR(c.fov_deg, 39.3, 0.05);
  std::map<std::string, const Object*> by_name;
  for (const Object& o : s.objects) by_name[o.name] = &o;
  for (const char* n : {"floor", "ceiling", "back-wall", "left-wall", "right-wall", "short-block", "tall-block"})
    ASSERT_TRUE(by_name.count(n)) << n;
  // Red left wall (x ~ 556, on the camera's left), green right wall (x = 0).
  const RGB red = by_name["left-wall"]->reflectance, green = by_name["right-wall"]->reflectance;
  EXPECT_GT(red[0], 4 * red[1]);
  EXPECT_GT(green[1], 2 * green[0]);
  const Vec3 right = (c.target - c.eye).cross(c.up).normalized();
  EXPECT_LT(right.x(), 0);  // +x is on the left of the image
  // Walls face into the box, blocks face out; the ceiling has an opening exactly where the light is.
  const Vec3 centre(278, 274.4, 279.6);
  for (const Object& o : s.objects) {
    const bool block = o.name.find("block") != std::string::npos;
    Vec3 bc = Vec3::Zero();
    int k = 0;
    for (PolygonId p : o.polygons)
      for (VertexId v : s.polygons[p].vertices) bc += s.vertices[v], ++k;
    bc /= k;
    for (PolygonId p : o.polygons) {
      const Polygon& f = s.polygons[p];
      Vec3 fc = Vec3::Zero();
      for (VertexId v : f.vertices) fc += s.vertices[v];
      fc /= f.vertices.size();
      if (block)
        EXPECT_GT(f.normal.dot(fc - bc), 0) << o.name;
      else
        EXPECT_GT(f.normal.dot(centre - fc), 0) << o.name;
    }
  }
  double ceiling = 0;
  for (PolygonId p : by_name["ceiling"]->polygons) ceiling += s.polygons[p].area;
  EXPECT_NEAR(ceiling, 556.0 * 559.2 - 130.0 * 105.0, 1e-6);
  double floor = 0;
  for (PolygonId p : by_name["floor"]->polygons) floor += s.polygons[p].area;
  EXPECT_NEAR(floor, 0.5 * 559.2 * (552.8 + 549.6), 1e-6);  // a trapezoid
}

TEST(Builtin, OfficeScalesPast100kPolygons) {
  // Its build time is a benchmark figure (docs/BENCHMARKS.md), not a test: no wall-clock limit.
  const Scene s = make_builtin_scene("office-200");
  EXPECT_GE(s.polygons.size(), 100000u);
  EXPECT_GE(s.emitters.size(), 4u);
  EXPECT_TRUE(s.warnings.empty());
  EXPECT_TRUE(scene_invariant_violations(s).empty());
  int single = 0;
  for (const Edge& e : s.edges) single += e.polygons.size() != 2;
  EXPECT_EQ(single, 0);
  // Counts grow linearly with N.
  const size_t n10 = make_builtin_scene("office-10").polygons.size(),
               n20 = make_builtin_scene("office-20").polygons.size();
  EXPECT_NEAR(double(n20) / n10, 2.0, 0.1);
}

TEST(Builtin, UnknownNamesAreInputErrors) {
  for (const char* bad : {"nope", "office-", "office-0", "office-x", "office-100000", ""}) {
    try {
      make_builtin_scene(bad);
      ADD_FAILURE() << bad;
    } catch (const InputError& e) {
      EXPECT_EQ(std::string(e.what()).rfind(std::string("builtin:") + bad + ": ", 0), 0u) << e.what();
    }
  }
  try {
    load_scene("builtin:nope");
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("cornell"), std::string::npos);  // lists the names
  }
}

// The desk scenes' "Src 2" variants (paper Table 2): the same scene with the light twice as wide
// and deep about its centre.
TEST(Builtin, DeskScenesWithTheLargerLight) {
  for (const char* name : {"desk", "desk-chair", "2desks", "2desks-2chairs"}) {
    const Scene a = make_builtin_scene(name), b = make_builtin_scene(std::string(name) + "-src2");
    EXPECT_EQ(a.polygons.size(), b.polygons.size()) << name;
    ASSERT_EQ(b.emitters.size(), 1u);
    EXPECT_NEAR(b.emitters[0].area, 4 * a.emitters[0].area, 1e-9) << name;
    EXPECT_TRUE(b.warnings.empty()) << name;
  }
}

}  // namespace
}  // namespace penumbra

// D0 contact lines (paper §3, events/contacts.h) against brute force: every (scene edge,
// polygon of another object) pair whose edge lies in the polygon's plane, over all polygons (no
// voxel grid), and the part of the edge inside the polygon found by sampling points along the
// edge and testing each with the exact point-in-polygon predicate — no segment/edge crossings,
// no clipping. d0_contacts must list exactly those pairs and cover exactly those points.
#include <gtest/gtest.h>

#include <map>
#include <set>

#include "events/contacts.h"
#include "events/voxel_grid.h"
#include "oracle_scenes.h"

namespace penumbra {
namespace {

using testing::distance_to_outline;
using testing::side_of_polygon;

struct D0Check {
  long pairs = 0;          // (edge, polygon) pairs with the edge in the plane
  long samples = 0;        // decided sample points
  long covered = 0;        // ... inside their polygon
  long contact_pairs = 0;  // pairs with a contact
};

D0Check check_d0(const Scene& scene) {
  const double scale = scene.bounds().extent(), tol = 1e-7 * scale;
  const VoxelGrid grid(scene);
  const std::vector<ContactSegment> got = d0_contacts(scene, grid, tol);
  std::map<std::pair<EdgeId, PolygonId>, std::vector<ContactSegment>> by_pair;
  for (const ContactSegment& c : got) by_pair[{c.edge, c.receiver}].push_back(c);
  // Deterministic order: by edge.
  for (size_t i = 1; i < got.size(); ++i) EXPECT_LE(got[i - 1].edge, got[i].edge) << scene.source;

  D0Check out;
  constexpr int kSamples = 97;
  for (EdgeId e = 0; e < EdgeId(scene.edges.size()); ++e) {
    const Edge& ed = scene.edges[e];
    const Vec3 a = scene.vertices[ed.v0], b = scene.vertices[ed.v1];
    const double len = (b - a).norm();
    for (PolygonId p = 0; p < PolygonId(scene.polygons.size()); ++p) {
      const Polygon& poly = scene.polygons[p];
      const auto key = std::make_pair(e, p);
      const auto it = by_pair.find(key);
      if (poly.object == ed.object || std::abs(poly.normal.dot(a) - poly.offset) > tol ||
          std::abs(poly.normal.dot(b) - poly.offset) > tol) {
        EXPECT_TRUE(it == by_pair.end()) << scene.source << ": edge " << e << " listed on polygon " << p
                                         << " although it is not in its plane (or is of the same object)";
        continue;
      }
      ++out.pairs;
      Bounds3 box;
      for (VertexId v : poly.vertices) box.extend(scene.vertices[v]);
      const double size = box.extent();
      const std::vector<ContactSegment> none;
      const std::vector<ContactSegment>& segs = it == by_pair.end() ? none : it->second;
      for (const ContactSegment& c : segs) {  // on the edge and on the polygon's plane
        for (const Vec3& x : {c.a, c.b}) {
          EXPECT_LE(testing::distance_to_segment(x, a, b), tol) << scene.source << " edge " << e;
          EXPECT_LE(std::abs(poly.normal.dot(x) - poly.offset), 1e-12 * scale) << scene.source << " edge " << e;
        }
      }
      bool any_inside = false, decided_outside = false;
      for (int i = 0; i < kSamples; ++i) {
        const double t = (i + 0.5) / kSamples;
        Vec3 x = a + t * (b - a);
        x -= (poly.normal.dot(x) - poly.offset) * poly.normal;  // onto the plane (moves it <= tol)
        // A point on the outline is in contact (a contact along a receiver's outline is kept);
        // points near it, within 1e-6 of the scene size, are where a contact ends within
        // rounding: either answer is right there.
        const double d = distance_to_outline(scene, p, x);
        const bool on_outline = d <= 1e-10 * size;
        if (!on_outline && d < 1e-6 * scale) continue;
        const bool inside = on_outline || side_of_polygon(scene, p, x) == PolygonSide::Inside;
        bool covered = false;
        for (const ContactSegment& c : segs) {
          const double ta = (c.a - a).dot(b - a) / (len * len), tb = (c.b - a).dot(b - a) / (len * len);
          covered |= std::min(ta, tb) <= t && t <= std::max(ta, tb);
        }
        ++out.samples;
        out.covered += inside;
        any_inside |= inside;
        decided_outside |= !inside;
        EXPECT_EQ(covered, inside) << scene.source << ": edge " << e << " (" << a.transpose() << " -> " << b.transpose()
                                   << ") at t = " << t << " on polygon " << p << ": the point is "
                                   << (on_outline ? "on the outline of" : (inside ? "inside" : "outside"))
                                   << " the polygon";
      }
      if (any_inside) ++out.contact_pairs;
      if (!any_inside && decided_outside) {
        EXPECT_TRUE(segs.empty()) << scene.source << ": edge " << e << " lists a contact on polygon " << p
                                  << " where no sampled point is inside it";
      }
    }
  }
  return out;
}

TEST(D0Contacts, MatchBruteForceOnRandomBlocks) {
  long contacts = 0, partial = 0;
  for (unsigned seed = 1; seed <= 12; ++seed) {
    const Scene scene = testing::random_blocks_scene(seed);
    ASSERT_FALSE(testing::interpenetrates(scene)) << scene.source;
    const D0Check c = check_d0(scene);
    contacts += c.contact_pairs;
    partial += c.samples - c.covered;
  }
  // The scenes have contacts (boxes and prisms on the floor, stacked boxes) and partial ones
  // (the box over the floor's notch: points of its edges outside the floor).
  EXPECT_GT(contacts, 12 * 4);
  EXPECT_GT(partial, 0);
  std::printf("random blocks: %ld edge/polygon pairs in contact, %ld sampled points outside\n", contacts, partial);
}

TEST(D0Contacts, MatchBruteForceOnBuiltinAndSharedScenes) {
  long contacts = 0;
  for (const std::string& name : testing::oracle_scene_names(testing::have_shared_scenes())) {
    const Scene scene = load_scene(name);
    contacts += check_d0(scene).contact_pairs;
  }
  EXPECT_GT(contacts, 20);
  std::printf("builtin and shared scenes: %ld edge/polygon pairs in contact\n", contacts);
}

// A hand case with a known answer: a unit cube resting half over the edge of a floor square;
// the contact lines on the floor are the two bottom edges along x (their halves over the
// floor) and the bottom edge x = 0.5 inside the floor.
TEST(D0Contacts, CubeHalfOverTheFloorsEdge) {
  SceneBuilder b("test:cube-over-edge");
  const ObjectId floor = b.add_object("floor", RGB::Constant(0.8), false);
  b.add_polygon(floor, {{-2, -2, 0}, {1, -2, 0}, {1, 2, 0}, {-2, 2, 0}}, "floor");
  const ObjectId cube = b.add_object("cube", RGB::Constant(0.5), false);
  b.add_box(cube, Vec3(0.5, -0.5, 0), Vec3(1.5, 0.5, 1), "cube");
  b.add_emitter("light", {{0, 0, 3}, {0, 1, 3}, {1, 1, 3}, {1, 0, 3}}, RGB::Constant(10), "light");
  const Scene scene = b.build();
  const VoxelGrid grid(scene);
  const auto got = d0_contacts(scene, grid, 1e-7 * scene.bounds().extent());
  double length = 0;
  int on_floor = 0;
  for (const ContactSegment& c : got)
    if (c.receiver == 0) ++on_floor, length += (c.b - c.a).norm();
  // The bottom face's 4 edges: y = -0.5 and y = 0.5 from x = 0.5 to 1 (0.5 each), x = 0.5 (1),
  // x = 1.5 (outside the floor: none).
  EXPECT_EQ(on_floor, 3);
  EXPECT_NEAR(length, 2.0, 1e-12);
  check_d0(scene);
}

}  // namespace
}  // namespace penumbra

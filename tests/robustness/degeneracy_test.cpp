// The degeneracy suite: named scenes built around one degenerate configuration each (paper §3
// assumes general position; real models do not). Each is meshed (the default events),
// every receiver mesh must validate(), and the verifier (explicit backprojection at several
// points of every face, the oracle) must find every face complete — with the per-face explicit
// lists (what the mesh itself gets right) and with the incremental ones (§4.1) — unless the
// case is marked (see Expect): then the verifier's findings are printed as "[ report ]" lines.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "robustness/robustness_support.h"

namespace penumbra::testing {
namespace {

// Square light [0,1]^2 at z = 2 facing down over a floor z = 0.
SceneBuilder base(const std::string& name, bool floor = true) {
  SceneBuilder b("degenerate:" + name);
  b.add_emitter("light", {{0, 0, 2}, {0, 1, 2}, {1, 1, 2}, {1, 0, 2}}, RGB::Constant(10), "light");
  if (floor) {
    const ObjectId f = b.add_object("floor", RGB::Constant(0.8), false);
    b.add_polygon(f, {{-3, -3, 0}, {4, -3, 0}, {4, 4, 0}, {-3, 4, 0}}, "floor");
  }
  return b;
}

void add_plate(SceneBuilder& b, const std::string& name, std::vector<Vec3> v, bool two_sided = false) {
  const ObjectId o = b.add_object(name, RGB::Constant(0.5), two_sided);
  b.add_polygon(o, v, name);
}

void add_box(SceneBuilder& b, const std::string& name, const Vec3& lo, const Vec3& hi) {
  const ObjectId o = b.add_object(name, RGB::Constant(0.5), false);
  b.add_box(o, lo, hi, name);
}

// A blocker edge whose line passes through light vertex (0, 0, 2): that vertex's EV wedge with
// the edge is degenerate (a line, not a plane).
Scene edge_through_light_vertex() {
  SceneBuilder b = base("edge-through-light-vertex");
  add_plate(b, "plate", {{0.2, 0.2, 1.6}, {0.45, 0.45, 1.1}, {0.7, 0.15, 1.3}}, true);
  return b.build();
}

// A blocker polygon lying in the light's plane beside it (a ceiling tile): not a blocker of
// anything (on the emitter plane), a receiver of nothing.
Scene face_coplanar_with_light() {
  SceneBuilder b = base("face-coplanar-with-light");
  add_plate(b, "tile", {{1.2, 0, 2}, {1.2, 1, 2}, {1.8, 1, 2}, {1.8, 0, 2}});
  add_plate(b, "plate", {{0.3, 0.25, 1.0}, {0.7, 0.27, 1.0}, {0.68, 0.65, 1.0}, {0.31, 0.63, 1.0}});
  return b.build();
}

// The light set into a ceiling: both in z = 2, the ceiling facing down around it.
Scene light_coplanar_with_wall() {
  SceneBuilder b = base("light-coplanar-with-wall");
  add_plate(b, "ceiling", {{-3, -3, 2}, {-3, 4, 2}, {4, 4, 2}, {4, -3, 2}});
  add_plate(b, "plate", {{0.3, 0.25, 1.0}, {0.7, 0.27, 1.0}, {0.68, 0.65, 1.0}, {0.31, 0.63, 1.0}});
  return b.build();
}

// A two-sided single polygon as the only blocker (receivers on both sides of it).
Scene two_sided_polygon() {
  SceneBuilder b = base("two-sided-polygon");
  add_plate(b, "sheet", {{0.1, 0.1, 1.2}, {0.75, 0.12, 1.2}, {0.72, 0.8, 1.2}, {0.08, 0.75, 1.2}}, true);
  return b.build();
}

// A zero-thickness plate: the same square twice in one object, facing up and down (a closed
// surface of volume zero).
Scene zero_thickness_plate() {
  SceneBuilder b = base("zero-thickness-plate");
  const ObjectId o = b.add_object("plate", RGB::Constant(0.5), false);
  const std::vector<Vec3> up = {{0.2, 0.25, 0.9}, {0.8, 0.27, 0.9}, {0.78, 0.8, 0.9}, {0.22, 0.78, 0.9}};
  b.add_polygon(o, up, "plate top");
  b.add_polygon(o, {up[3], up[2], up[1], up[0]}, "plate bottom");
  return b.build();
}

// T-junctions: a blocker polygon whose edge ends inside another polygon's edge (same object),
// and a floor of three tiles whose shared edge ends inside the third tile's edge.
Scene t_junctions() {
  SceneBuilder b = base("t-junctions", false);
  const ObjectId f = b.add_object("floor", RGB::Constant(0.8), false);
  b.add_polygon(f, {{-3, -3, 0}, {0.45, -3, 0}, {0.45, 4, 0}, {-3, 4, 0}}, "tile a");
  b.add_polygon(f, {{0.45, -3, 0}, {4, -3, 0}, {4, 0.35, 0}, {0.45, 0.35, 0}}, "tile b");
  b.add_polygon(f, {{0.45, 0.35, 0}, {4, 0.35, 0}, {4, 4, 0}, {0.45, 4, 0}}, "tile c");
  const ObjectId o = b.add_object("tee", RGB::Constant(0.5), true);
  b.add_polygon(o, {{0.15, 0.2, 1}, {0.85, 0.22, 1}, {0.84, 0.42, 1}, {0.14, 0.4, 1}}, "bar");
  b.add_polygon(o, {{0.4, 0.41, 1}, {0.6, 0.415, 1}, {0.6, 0.8, 1}, {0.4, 0.8, 1}}, "stem");
  return b.build();
}

// Coincident edges of different objects: two coplanar plates sharing an edge, a third touching
// their corner with edges collinear to theirs, a fourth apart with collinear edges.
Scene coincident_edges() {
  SceneBuilder b = base("coincident-edges");
  add_plate(b, "a", {{0.1, 0.2, 1.0}, {0.5, 0.2, 1.0}, {0.5, 0.7, 1.0}, {0.1, 0.7, 1.0}});
  add_plate(b, "b", {{0.5, 0.2, 1.0}, {0.9, 0.2, 1.0}, {0.9, 0.7, 1.0}, {0.5, 0.7, 1.0}});
  add_plate(b, "c", {{0.9, 0.7, 1.0}, {1.2, 0.7, 1.0}, {1.2, 0.9, 1.0}, {0.9, 0.9, 1.0}});
  add_plate(b, "d", {{1.3, 0.2, 1.0}, {1.6, 0.2, 1.0}, {1.6, 0.7, 1.0}, {1.3, 0.7, 1.0}});
  return b.build();
}

// The same as boxes: two boxes sharing a face. Their side planes cut the light, so the visible
// region also changes at non-emitter EV events.
Scene coincident_boxes() {
  SceneBuilder b = base("coincident-boxes");
  add_box(b, "left", {0.15, 0.2, 0.8}, {0.5, 0.7, 1.0});
  add_box(b, "right", {0.5, 0.2, 0.8}, {0.8, 0.7, 1.0});
  return b.build();
}

// Objects touching at a single point: two coplanar plates corner to corner.
Scene touching_at_a_vertex() {
  SceneBuilder b = base("touching-at-a-vertex");
  add_plate(b, "low", {{0.1, 0.1, 1.0}, {0.5, 0.1, 1.0}, {0.5, 0.5, 1.0}, {0.1, 0.5, 1.0}});
  add_plate(b, "high", {{0.5, 0.5, 1.0}, {0.9, 0.5, 1.0}, {0.9, 0.9, 1.0}, {0.5, 0.9, 1.0}});
  return b.build();
}

// A plate standing on the floor on one vertex (its plane rises away from the light, so it cuts
// nothing): a point contact with the receiver.
Scene standing_on_a_vertex() {
  SceneBuilder b = base("standing-on-a-vertex");
  add_plate(b, "leaning", {{1.5, 0.5, 0.0}, {2.0, 0.3, 0.5}, {2.0, 0.7, 0.5}}, true);
  return b.build();
}

// A sliver triangle of aspect ratio 1e-6 as a blocker, and a sliver strip as a receiver.
Scene thin_slivers() {
  SceneBuilder b = base("thin-slivers");
  add_plate(b, "needle", {{0.15, 0.5, 1.0}, {0.85, 0.5, 1.0}, {0.5, 0.5 + 0.7e-6, 1.0}}, true);
  add_plate(b, "strip", {{0.1, 0.3, 0.5}, {0.9, 0.3, 0.5}, {0.9, 0.3 + 0.8e-6, 0.5}, {0.1, 0.3 + 0.8e-6, 0.5}});
  add_plate(b, "blocker", {{0.3, 0.1, 1.1}, {0.6, 0.12, 1.1}, {0.58, 0.4, 1.1}, {0.31, 0.38, 1.1}});
  return b.build();
}

// A receiver 6e-6 across (diagonal 8.5e-6) in a scene of diagonal 10.1: 8.4e-7 of it, in the
// penumbra of a blocker whose shadow boundaries cross it.
Scene tiny_receiver() {
  SceneBuilder b = base("tiny-receiver");
  add_plate(b, "blocker", {{0.2, 0.2, 1.0}, {0.8, 0.21, 1.0}, {0.79, 0.8, 1.0}, {0.21, 0.79, 1.0}});
  const double h = 0.3e-5;
  // On the trace of the wedge from light vertex (0, 0, 2) through the middle of the blocker's
  // edge (0.2, 0.2, 1) - (0.21, 0.79, 1): (0.205, 0.495, 1) seen from the vertex, at z = 0.3.
  const Vec3 c(0.205 * 1.7, 0.495 * 1.7, 0.3);
  add_plate(b, "speck", {c + Vec3(-h, -h, 0), c + Vec3(h, -h, 0), c + Vec3(h, h, 0), c + Vec3(-h, h, 0)});
  return b.build();
}

// What each scene must show. Verified: every face complete, with the per-face explicit lists
// and with the incremental ones. ExplicitVerified: the mesh is complete (explicit lists), the
// incremental update rule goes wrong on some faces (printed, a known defect of §4.1's rules on
// this configuration). Reported: the mesh lacks events here; validity is checked, completeness
// and the verifier's guess of the missing event are printed.
enum class Expect { Verified, ExplicitVerified, Reported };

struct Case {
  const char* name;
  Scene (*make)();
  Expect expect;
};

const Case kCases[] = {
    {"edge_through_light_vertex", edge_through_light_vertex, Expect::Verified},
    {"face_coplanar_with_light", face_coplanar_with_light, Expect::Verified},
    {"light_coplanar_with_wall", light_coplanar_with_wall, Expect::Verified},
    {"two_sided_polygon", two_sided_polygon, Expect::Verified},
    {"zero_thickness_plate", zero_thickness_plate, Expect::Verified},
    {"t_junctions", t_junctions, Expect::Verified},
    {"coincident_edges", coincident_edges, Expect::Verified},
    // Side planes cut the light: complete since non-emitter EV events are meshed by default.
    {"coincident_boxes", coincident_boxes, Expect::Verified},
    {"touching_at_a_vertex", touching_at_a_vertex, Expect::Verified},
    {"standing_on_a_vertex", standing_on_a_vertex, Expect::Verified},
    {"thin_slivers", thin_slivers, Expect::Verified},
    {"tiny_receiver", tiny_receiver, Expect::Verified},
};

class Degeneracy : public ::testing::TestWithParam<Case> {};

TEST_P(Degeneracy, MeshValidAndVerified) {
  const Case& c = GetParam();
  for (BpMethod method : {BpMethod::Explicit, BpMethod::Incremental}) {
    const char* mname = method == BpMethod::Explicit ? "explicit" : "incremental";
    SCOPED_TRACE(mname);
    const auto m = mesh_with_backprojections(c.make(), method);
    ASSERT_GT(m->stats.s, 0);
    if (std::string(c.name) == "tiny_receiver") {  // the speck is meshed, and shadow edges cross it
      const ReceiverRecord* speck = m->dm.find(PolygonId(m->scene.polygons.size() - 1), 0);
      ASSERT_NE(speck, nullptr);
      EXPECT_GE(speck->mesh->bounded_faces().size(), 2u);
    }
    for (const ReceiverRecord& r : m->dm.receivers()) EXPECT_EQ(r.mesh->validate(), "") << "receiver " << r.polygon;
    const VerifyReport rep = verify_mesh(*m, 4);
    std::printf(
        "[ report   ] %s (%s): %ld faces (%ld light, %ld penumbra, %ld umbra), %ld of %ld complete, worst error %.3g\n",
        c.name, mname, m->stats.s, m->bp_stats.faces_light, m->bp_stats.faces_penumbra, m->bp_stats.faces_umbra,
        rep.faces_complete, rep.faces_checked, rep.worst_relative_error);
    for (const IncompleteFace& f : rep.incomplete)
      std::printf("[ report   ]   incomplete: receiver %d face %d: %s\n     stored %s\n     expect %s\n", f.polygon,
                  f.face, f.likely_missing.c_str(), f.stored.c_str(), f.expected.c_str());
    // rep.locate_disagreements is not checked: it also counts points within the snap distance
    // of an edge (locate answers "edge" there), frequent in the thin faces these scenes make.
    const bool check =
        c.expect == Expect::Verified || (c.expect == Expect::ExplicitVerified && method == BpMethod::Explicit);
    if (check) { EXPECT_TRUE(rep.pass()) << rep.faces_complete << " of " << rep.faces_checked << " complete"; }
  }
}

INSTANTIATE_TEST_SUITE_P(Suite, Degeneracy, ::testing::ValuesIn(kCases),
                         [](const ::testing::TestParamInfo<Case>& i) { return std::string(i.param.name); });

}  // namespace
}  // namespace penumbra::testing

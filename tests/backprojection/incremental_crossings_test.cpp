// The incremental update (paper §4.1) across every mesh edge of the builtin scenes against the
// explicit backprojection (the oracle) on both sides: wherever the explicit lists of both faces
// are complete (the verifier on per-face explicit lists), the crossing from either side must
// give the other side's explicit lists.
#include <gtest/gtest.h>

#include <cstdlib>
#include <map>

#include "face_bp_support.h"
#include "scene/builder.h"

namespace penumbra {
namespace {

// An axis-aligned box [lo, hi] of its own object, rotated by `angle` about the vertical through (cx, cy).
void add_rotated_box(SceneBuilder& b, const std::string& name, const Vec3& lo, const Vec3& hi, double cx, double cy,
                     double angle) {
  const ObjectId o = b.add_object(name, RGB::Constant(0.5), false);
  Vec3 c[8];
  for (int i = 0; i < 8; ++i)
    c[i] = testing::rot_z(Vec3((i & 1) ? hi.x() : lo.x(), (i & 2) ? hi.y() : lo.y(), (i & 4) ? hi.z() : lo.z()), cx, cy,
                          angle);
  b.add_hexahedron(o, c, name);
}

// A builtin scene meshed on one thread.
std::unique_ptr<testing::MeshedScene> mesh_builtin(const char* name) {
  MeshingOptions o;
  o.threads = 1;
  return testing::mesh_it(make_builtin_scene(name), o);
}

// Every crossing of `m` against the explicit lists on both sides (printed): none wrong.
testing::CrossingTally crossings_agree(testing::MeshedScene& m, const char* name) {
  testing::CrossingTally t = testing::cross_every_edge(m);
  t.print(name);
  EXPECT_EQ(t.wrong, 0) << name;
  return t;
}

// The traversal of a builtin scene against the explicit lists: no face lost (incremental lists
// incomplete where the explicit ones are complete), at most `most_fallbacks` fallbacks.
void expect_traversal(const char* name, long most_fallbacks) {
  const auto m = mesh_builtin(name);
  long fallbacks = 0;
  EXPECT_EQ(testing::faces_lost_by_incremental(*m, &fallbacks), 0) << name;
  EXPECT_LE(fallbacks, most_fallbacks) << name;
  std::printf("[ report   ] %s: %ld fallbacks\n", name, fallbacks);
}

TEST(IncrementalCrossings, BuiltinScenesAgreeWithExplicitOnBothSides) {
  const char* env = std::getenv("PENUMBRA_CROSSING_SCENES");
  std::vector<std::string> scenes = {"table"};
  if (env) {
    scenes.clear();
    std::string s(env);
    for (size_t a = 0; a < s.size();) {
      size_t b = s.find(',', a);
      if (b == std::string::npos) b = s.size();
      scenes.push_back(s.substr(a, b - a));
      a = b + 1;
    }
  }
  for (const std::string& name : scenes) {
    MeshingOptions o;
    o.threads = 1;
    o.eeee = o.eee = true;
    const auto m = testing::mesh_it(make_builtin_scene(name), o);
    const testing::CrossingTally t = testing::cross_every_edge(*m);
    t.print(name);
    EXPECT_EQ(t.wrong, 0) << name;
  }
}

// An axis-aligned plate under the square light: every plate edge e is parallel to two emitter
// edges, so all triple points along e' meet an emitter edge's line E at once (Fig. 7 at E's end
// vertices, Fig. 8 at e's end vertices, on one mesh edge). e's two vertices crossing E: the notch
// entering ("N+") and withdrawing ("N-"); with E's ends too (the larger plate reaches past the
// light's edges): the boundary switching from e' to E ("S"), the strip between them appearing
// ("S+") and vanishing ("S-"). Every one agrees with the explicit lists.
TEST(IncrementalRules, BlockerEdgeParallelToAnEmitterEdge) {
  std::map<std::string, long> used;
  for (double h : {0.2, 0.35}) {
    const auto m = testing::mesh_it(testing::rotated_plate_scene(h, 1.0, 0.0));
    const testing::CrossingTally t = testing::cross_every_edge(*m);
    t.print("axis-aligned plate h=" + std::to_string(h));
    EXPECT_EQ(t.wrong, 0);
    EXPECT_GT(t.ok, 40);
    for (const char* r : {"N+ ", "N- ", "S ", "S+ ", "S- "}) used[r] += t.ok_using(r);
    long fallbacks = 0;
    EXPECT_EQ(testing::faces_lost_by_incremental(*m, &fallbacks), 0);
  }
  for (const char* r : {"N+ ", "N- ", "S ", "S+ ", "S- "}) EXPECT_GT(used[r], 0) << "rule " << r << " never used";
}

// Two plates at different heights, rotated alike (so their edges are parallel to each other and
// to no light edge): both vertices of an edge of the lower plate cross the projection of the
// upper plate's parallel edge at once (two non-emitter EV generators with one scene edge), the
// notch of N+ / N- on a scene line. Every crossing agrees with the explicit lists.
TEST(IncrementalRules, BlockerEdgeParallelToASceneEdge) {
  SceneBuilder b = testing::floor_and_square_light("test:parallel-plates");
  auto plate = [&](const std::string& name, double cx, double cy, double h, double z) {
    const ObjectId o = b.add_object(name, RGB::Constant(0.5), false);
    std::vector<Vec3> q = {{cx - h, cy - h, z}, {cx + h, cy - h, z}, {cx + h, cy + h, z}, {cx - h, cy + h, z}};
    for (Vec3& p : q) p = testing::rot_z(p, 0.5, 0.5, 0.3);
    b.add_polygon(o, q, name);
  };
  plate("upper", 0.5, 0.5, 0.17, 1.3);
  plate("lower", 0.62, 0.57, 0.13, 0.8);
  const auto m = testing::mesh_it(b.build());
  const testing::CrossingTally t = testing::cross_every_edge(*m);
  t.print("parallel plates");
  const long notches = t.ok_using("N");
  long strips = 0;
  EXPECT_GT(notches, 0);
  // The gap between the two plates' parallel edges opening at a light corner: two E_eEE triple
  // points (E0, e, e2) and (E1, e, e2) at once with e ∥ e2, a strip between two scene lines. The
  // first gives a long thin corner triangle whose apex lies off the light (seen from its
  // incentre, near where the lines met), the second cuts that apex off.
  for (auto& [rule, n] : t.ok_rules) strips += rule == "P2' P1 " ? n : 0;
  EXPECT_GT(strips, 0);
  EXPECT_EQ(t.wrong, 0);
}

// The gap between two parallel bars at different heights (a chair's seat and back, rotated so
// that their edges are parallel to each other and to no light edge), with a post in the middle of
// the gap: crossing the plane of the two parallel edges, the strip between their projections
// opens across the light at once. Where the light's edges bound it (E_eEE pairs) it appears
// whole; where the post hides its middle, or its far end lies beyond the post, a corner triangle
// would be wrong (the strip's other end is bounded by the post's lines, which the event does not
// name): the crossing must not claim it.
TEST(IncrementalRules, StripBetweenParallelEdgesOpening) {
  SceneBuilder b = testing::floor_and_square_light("test:parallel-bars");
  auto box = [&](const std::string& name, const Vec3& lo, const Vec3& hi) {
    add_rotated_box(b, name, lo, hi, 0.5, 0.5, 0.21);
  };
  box("seat", {-0.3, 0.25, 0.8}, {1.3, 0.45, 0.85});
  box("back", {-0.3, 0.5, 1.2}, {1.3, 0.6, 1.25});
  box("post", {0.42, 0.43, 0.92}, {0.52, 0.48, 1.13});
  const auto m = testing::mesh_it(b.build());
  const testing::CrossingTally t = testing::cross_every_edge(*m);
  t.print("parallel bars");
  EXPECT_EQ(t.wrong, 0);
  long fallbacks = 0;
  EXPECT_EQ(testing::faces_lost_by_incremental(*m, &fallbacks), 0);
  std::printf("[ report   ] parallel bars: %ld fallbacks\n", fallbacks);
}

// Books standing on a desk near its back edge, touching each other (builtin:2desks): from the
// floor behind the desk, the top back edge of the shorter middle book (parallel to the desk's back
// edge, its ends on its neighbours' edges) passes over the desk edge's projection at once along
// the window between the neighbours: the boundary switches from the desk edge to the book's
// ("Sl"), and back. Every crossing agrees with the explicit lists.
TEST(IncrementalRules, ParallelSceneEdgeSwitchesTheBoundary) {
  SceneBuilder b = testing::floor_and_square_light("test:books");
  auto box = [&](const std::string& name, const Vec3& lo, const Vec3& hi) {
    const ObjectId o = b.add_object(name, RGB::Constant(0.5), false);
    Vec3 c[8];
    for (int i = 0; i < 8; ++i)
      c[i] = Vec3((i & 1) ? hi.x() : lo.x(), (i & 2) ? hi.y() : lo.y(), (i & 4) ? hi.z() : lo.z());
    b.add_hexahedron(o, c, name);
  };
  box("desk-top", {-0.5, -0.5, 0.7}, {1.5, 0.6, 0.74});
  box("book-0", {0.30, 0.35, 0.74}, {0.33, 0.56, 0.96});
  box("book-1", {0.33, 0.35, 0.74}, {0.36, 0.56, 0.94});
  box("book-2", {0.36, 0.35, 0.74}, {0.39, 0.56, 0.98});
  const auto m = testing::mesh_it(b.build());
  const testing::CrossingTally t = testing::cross_every_edge(*m);
  t.print("books");
  const long switches = t.ok_using("Sl ");
  EXPECT_GT(switches, 0);
  EXPECT_EQ(t.wrong, 0);
}

// The chairs' arm pads over their seat edges and the books on the desks (builtin:desk-chair,
// builtin:2desks-2chairs): where a parallel edge's projection covers one end of a boundary piece
// up to the projection of its end vertex, the boundary steps onto it ("Sl+"); where it spans the
// piece, it switches ("Sl"). Every such crossing between faces with complete explicit lists gives
// the other side's explicit lists. A corner triangle straddling a corner of the region (cut there
// by a line the event does not name) is not judged hidden ("P0"): 2 wrong non-emitter EV crossings
// on desk-chair's floor before. Nor is one that a scene line parallel to one of its lines crosses
// (an EEE triangle whose near part, bounded by e588 ∥ e546 on the chair's seat and back, is seen
// while its witness is hidden: 1 wrong crossing there before, kept off a face only by the
// traversal's order); that crossing has no rule (a fallback).
TEST(IncrementalRules, ParallelSceneEdgesOfTheDeskScenes) {
  long steps = 0, switches = 0;
  for (auto [name, most_wrong] : {std::pair{"desk-chair", 0L}, std::pair{"2desks-2chairs", 0L}}) {
    MeshingOptions o;
    o.threads = 1;
    const auto m = testing::mesh_it(make_builtin_scene(name), o);
    const testing::CrossingTally t = testing::cross_every_edge(*m);
    t.print(name);
    steps += t.ok_using("Sl+ ");
    switches += t.ok_using("Sl ");
    for (auto& [kind, n] : t.by_kind)
      EXPECT_TRUE(kind.find("WRONG") == std::string::npos || kind.find("Sl") == std::string::npos)
          << name << ": " << kind;
    EXPECT_LE(t.wrong, most_wrong) << name;
  }
  EXPECT_GT(steps, 0);
  EXPECT_GT(switches, 0);
}

// The traversal of builtin:desk-chair against the explicit lists: faces whose incremental lists
// are incomplete where the explicit ones are complete, and faces computed explicitly because no
// crossing into them succeeded (fallbacks), may only fall. A corner triangle or strip that a
// crossing makes from nothing is checked against the other polygons in the cone from the new point
// over it (new_loops_seen); a polygon reaching behind that point or beyond the light (a chair arm
// post's neighbouring faces) is clipped to the cone, not taken to hide the loop (75 fallbacks
// before, 61 after); the shadow rays leave out the edges along the receiver's own horizon, whose
// outer side lies behind it (61 before, 41 after); a non-emitter EV event at a vertex on the
// receiver's horizon only renames the chord's end ("Hv": 2 faces lost on the chair seat's side
// before, 0 after; 35 fallbacks); an EEE corner triangle near a scene line parallel to one of its
// lines is not judged hidden (P0) from one witness (35 fallbacks before, 42 after: no wrong
// crossing left, ParallelSceneEdgesOfTheDeskScenes).
TEST(IncrementalRules, DeskChairTraversalLosesNoMoreFaces) { expect_traversal("desk-chair", 42); }

// Two boxes of different objects with their faces flush in one vertical plane through the
// light (a drawer front flush with a desk's side): crossing that plane flips both faces at
// once. Where one face was hidden behind the other's projection (F0), it may come out from
// behind it; the crossing then falls back rather than keep the lists.
TEST(IncrementalRules, CoplanarFacesOfTwoObjectsSeenEdgeOn) {
  SceneBuilder b = testing::floor_and_square_light("test:flush-boxes");
  auto box = [&](const std::string& name, const Vec3& lo, const Vec3& hi) {
    add_rotated_box(b, name, lo, hi, 0.5, 0.5, 0.2);
  };
  box("upper", {0.21, 0.26, 1.13}, {0.55, 0.71, 1.31});
  box("lower", {0.37, 0.32, 0.69}, {0.55, 0.83, 0.97});
  const auto m = testing::mesh_it(b.build());
  const testing::CrossingTally t = testing::cross_every_edge(*m);
  t.print("flush boxes");
  EXPECT_EQ(t.wrong, 0);
  long fallbacks = 0;
  EXPECT_EQ(testing::faces_lost_by_incremental(*m, &fallbacks), 0);
  std::printf("[ report   ] flush boxes: %ld fallbacks\n", fallbacks);
}

// A chair base's hub and two legs under the light, rotated so that no edge is parallel to a
// light edge: each
// leg's end rests on the hub's bottom edge (a T-contact), so seen from any point the leg's end
// vertices v project onto the hub edge's projection f', and the two objects' outline has a corner
// at v' between f' and the leg's bottom edge. A light edge sweeping over v' (Fig. 8), a scene edge
// (Fig. 9a) or the E_eEE surface of the light edge, the leg edge and f (the same plane: repeated
// on the mesh edge) flip that corner; the explicit lists contract the piece of the leg's end edge
// that the contact's rounding leaves a few ulps long to the one corner (backprojection/explicit.cpp),
// the form "Tn" puts lists in, so "Tn" has nothing left to do on them. Every crossing agrees with
// the explicit lists, and the traversal loses no face.
TEST(IncrementalRules, VertexRestingOnAnotherObjectsEdge) {
  SceneBuilder b = testing::floor_and_square_light("test:hub-and-legs");
  auto box = [&](const std::string& name, const Vec3& lo, const Vec3& hi) {
    add_rotated_box(b, name, lo, hi, 0.3, 0.4, 0.35);
  };
  box("hub", {0.18, 0.26, 0.5}, {0.42, 0.5, 0.62});
  box("leg-a", {0.24, 0.5, 0.5}, {0.3, 1.0, 0.56});
  box("leg-b", {0.42, 0.31, 0.5}, {0.85, 0.37, 0.56});
  const auto m = testing::mesh_it(b.build());
  const testing::CrossingTally t = testing::cross_every_edge(*m);
  t.print("hub and legs");
  std::printf("[ report   ] hub and legs: %ld crossings normalized by Tn\n", t.ok_using("Tn "));
  EXPECT_EQ(t.wrong, 0);  // 1 without the T-contact corner (and 15 fallbacks instead of 4)
  long fallbacks = 0;
  EXPECT_EQ(testing::faces_lost_by_incremental(*m, &fallbacks), 0);
  std::printf("[ report   ] hub and legs: %ld fallbacks\n", fallbacks);
  EXPECT_LE(fallbacks, 4);  // 15 without the T-contact corner
}

}  // namespace
}  // namespace penumbra

namespace penumbra {
namespace {

// Receivers whose own plane cuts the light (events/receiver_horizon.h): the sides of a box under
// the square light, rotated so that no edge is parallel to a light edge. From a point of a side
// every edge in its plane projects onto the horizon, so an emitter edge x vertex event at an
// in-plane vertex v only renames the chord's end ("H": the lists stay), or, where an edge at v
// leaves the plane as a silhouette, flips the corner between it and the horizon; explicit lists
// that keep v' on the chord or name its two ends by different in-plane edges are first put in
// one form ("Hn"). Every crossing agrees with the explicit lists of the other side (the same
// visible region: which in-plane edge names the chord is the explicit computation's choice at
// each point), and the traversal loses no face.
TEST(IncrementalRules, EventsOnTheReceiversOwnHorizon) {
  std::map<std::string, long> used;
  long fallbacks_total = 0;
  for (double angle : {0.15, 0.6}) {
    SceneBuilder b = testing::floor_and_square_light("test:box-sides-cut-the-light");
    const ObjectId o = b.add_object("box", RGB::Constant(0.5), false);
    Vec3 c[8];
    for (int i = 0; i < 8; ++i)
      c[i] = testing::rot_z(Vec3((i & 1) ? 0.72 : 0.31, (i & 2) ? 0.69 : 0.28, (i & 4) ? 1.05 : 0.55), 0.5, 0.5, angle);
    b.add_hexahedron(o, c, "box");
    const auto m = testing::mesh_it(b.build());
    const testing::CrossingTally t = testing::cross_every_edge(*m);
    t.print("box sides, angle " + std::to_string(angle));
    EXPECT_EQ(t.wrong, 0);
    for (const char* r : {"H ", "Hn "}) used[r] += t.ok_using(r);
    long fallbacks = 0;
    EXPECT_EQ(testing::faces_lost_by_incremental(*m, &fallbacks), 0);
    fallbacks_total += fallbacks;
  }
  EXPECT_GT(used["H "], 0);
  EXPECT_GT(used["Hn "], 0);
  std::printf("[ report   ] box sides: H x%ld, Hn x%ld, %ld fallbacks\n", used["H "], used["Hn "], fallbacks_total);
}

}  // namespace
}  // namespace penumbra

namespace penumbra {
namespace {

// builtin:2desks, every crossing against the explicit lists on both sides, for three rules:
// - a non-emitter EV event (v, e) with v on the receiver's own horizon (a chair seat's side, whose
//   in-plane edges at v are one line, the horizon, from every point of its plane): as for Fig. 8
//   there, only the chord's end is renamed ("Hv"), not a corner flipped (P4' gave a spike out to
//   v' and back on desk-chair's seat side and the chair hub of 2desks-2chairs);
// - a triple point two of whose lines are parallel on the emitter plane (a drawer handle's edge
//   parallel to a light edge, a drawer's top edge parallel to a lower drawer's side edge): the
//   crossing of the two is at infinity, so no splice may name it ("undefined position"), and the
//   lists stay ("P0|") only where shadow rays along the strip between the two lines agree with
//   them (the handle's strip entering the light was kept hidden: 1 wrong crossing before);
// - a corner triangle near the receiver's horizon judged by a ray that grazes the receiver's plane
//   (2desks-2chairs' chair seat front, checked by ParallelSceneEdgesOfTheDeskScenes).
// 3 wrong crossings before, 0 after.
TEST(IncrementalRules, HorizonVerticesAndParallelLinesOfTheDeskScenes) {
  const auto m = mesh_builtin("2desks");
  const testing::CrossingTally t = crossings_agree(*m, "2desks");
  EXPECT_GT(t.ok_using("Hv "), 0);
  EXPECT_GT(t.ok_using("P0| "), 0);
  long fallbacks = 0;
  EXPECT_EQ(testing::faces_lost_by_incremental(*m, &fallbacks), 0);  // 2 before
  EXPECT_LE(fallbacks, 31);                                          // 38 before
  std::printf("[ report   ] 2desks: %ld fallbacks\n", fallbacks);
}

// `s` rigidly rotated by `angle` about the vertical through (cx, cy): the same geometry, but
// lines parallel in `s` (axis-aligned edges) are parallel only up to rounding.
Scene rotated_copy(const Scene& s, double cx, double cy, double angle) {
  SceneBuilder b(s.source + " rotated");
  auto rot = [&](const Vec3& p) { return testing::rot_z(p, cx, cy, angle); };
  for (const Object& ob : s.objects) {
    const ObjectId o = b.add_object(ob.name, ob.reflectance, ob.two_sided);
    for (PolygonId pi : ob.polygons) {
      std::vector<Vec3> q;
      for (VertexId v : s.polygons[size_t(pi)].vertices) q.push_back(rot(s.vertices[size_t(v)]));
      b.add_polygon(o, q, ob.name);
    }
  }
  for (const Emitter& em : s.emitters) {
    std::vector<std::vector<Vec3>> holes;
    for (int l = 1; l < em.loops(); ++l) {
      holes.emplace_back();
      for (const Vec3& v : em.loop(l)) holes.back().push_back(rot(v));
    }
    std::vector<Vec3> outer;
    for (const Vec3& v : em.outer()) outer.push_back(rot(v));
    b.add_emitter(em.name, outer, em.radiance, em.name, holes);
  }
  return b.build();
}

// builtin:2desks rotated by a generic angle about the light's vertical: the drawer handles'
// edges stay parallel to light edges, but the plane through a point and such an edge meets the
// light edge's line ~1e16 light sizes away instead of not at all. Taking that for a crossing put
// the handle's strip back behind a corner triangle with a far-off vertex (P0, not P0|): "two
// lines parallel" is a scale-free test, the sine of their angle on the emitter plane
// (docs/ARCHITECTURE.md, robustness tolerances): no wrong corner triangle judged hidden (1
// wrong P0 before, and only 1 crossing took P0| instead of 315). The wrong crossings left are
// the crossing into a face from a neighbour that the explicit lists see empty since a sliver
// between two edges on one projected line (the rotation's rounding) is no region (P2' P4' Hr),
// and, before the parallel event's refusal (HandleEdgeBesideALightEdgeOfARotatedDesk), two
// emitter EV events at once on one mesh edge (P1 P1': a light vertex and a handle edge's end).
// They may only fall.
TEST(IncrementalRules, ParallelLinesOfARotatedDeskScene) {
  MeshingOptions o;
  o.threads = 1;
  const auto m = testing::mesh_it(rotated_copy(make_builtin_scene("2desks"), 0.3, -0.2, 0.7), o);
  const testing::CrossingTally t = testing::cross_every_edge(*m);
  t.print("2desks rotated");
  for (auto& [kind, n] : t.by_kind)
    EXPECT_TRUE(kind.find("WRONG") == std::string::npos || kind.find("P0") == std::string::npos) << kind;
  EXPECT_LE(t.wrong, 1);
  EXPECT_GT(t.ok_using("P0| "), 100);
}

// builtin:desk rigidly rotated by 0.37 rad about the vertical through the origin and through the
// light's centre: a drawer handle's edge e is parallel to a light edge E up to rounding, and one
// mesh edge holds the light's vertex reaching e' (Fig. 7) and e's end crossing E (Fig. 8). The
// parallel event's splice gives the explicit lists there, which check() refuses (a piece shorter
// than it allows); the flips one at a time then took E x e for a corner (P1 then P1', or P4' then
// P4) and put e' in place of E's piece (1 and 5 wrong crossings, accepted by the shadow rays).
// Left: crossings from a face whose explicit lists are empty since a sliver between two edges on
// one projected line is no region there (explicit.cpp) into one where they are not (P2' P4' Hr,
// as in ParallelLinesOfARotatedDeskScene).
TEST(IncrementalRules, HandleEdgeBesideALightEdgeOfARotatedDesk) {
  for (auto [cx, cy, receiver] : {std::tuple{0.0, 0.0, 63}, std::tuple{2.4, 2.55, 63}, std::tuple{2.4, 2.55, 105}}) {
    MeshingOptions o;
    o.threads = 1;
    const auto m = testing::mesh_it(rotated_copy(make_builtin_scene("desk"), cx, cy, 0.37), o);
    const testing::CrossingTally t = testing::cross_every_edge(*m, receiver);
    t.print("desk rotated about " + std::to_string(cx) + "," + std::to_string(cy));
    EXPECT_GT(t.ok, 0);
    long sliver = 0;
    for (auto& [kind, n] : t.by_kind)
      if (kind.find("WRONG") != std::string::npos) {
        EXPECT_NE(kind.find("[P2' P4' Hr ]"), std::string::npos) << kind << " receiver " << receiver;
        sliver += n;
      }
    EXPECT_LE(sliver, 2) << cx << "," << cy << " receiver " << receiver;
  }
}

// The traversal of builtin:2desks-2chairs against the explicit lists: no face lost, and the
// fallbacks may only fall. Crossings whose result equals the other side's explicit lists were
// refused by boundary_seen's single-precision rays next to short edges (a chair's corner
// triangles at the light's corners, 2e-5 of the light wide): a ray that disagrees with the lists
// is traced again with each hit confirmed in double precision, and rays nearer an edge than the
// tracer's point error decide nothing (59 fallbacks before, 51 after; 67 and 4 faces lost at
// the start of the eighth session); an EEE corner triangle near a scene line parallel to one of
// its lines is not judged hidden from one witness (51 before, 52 after).
TEST(IncrementalRules, TwoDesksTwoChairsTraversalLosesNoFace) { expect_traversal("2desks-2chairs", 52); }

// builtin:desk-src2 (the larger light): a drawer handle's edge parallel to a light edge enters the
// light between that edge and the drawer front's horizon, a part of the strip between the two
// parallel lines shorter than a sixteenth of the light: the rays along the strip step by halves
// from the triple point too (with steps of a sixteenth alone, "P0|" kept that piece hidden: 2
// wrong crossings before, 0 after).
TEST(IncrementalRules, ParallelStripsUnderTheLargerLight) {
  const auto m = mesh_builtin("desk-src2");
  EXPECT_GT(crossings_agree(*m, "desk-src2").ok_using("P0| "), 0);
}

}  // namespace
}  // namespace penumbra

namespace penumbra {
namespace {

// builtin:desk's right drawer front (receiver 93): its plane cuts the light, so from it every
// edge in that plane (the desk top's front edge, the handle's back edges) projects onto the
// horizon, and a chord along the horizon may be named by any of them whose projection holds it.
// The handle's bottom edge's line runs across the front: a chord named by it gives Eq. 1 no
// position along that line (the plane through the point and the edge is undefined there). A flip
// at the handle's corner (Fig. 7 and Fig. 8 on one mesh edge) named the chord by the handle's
// edge, which no longer holds it, and the traversal carried the name into the faces the handle's
// line crosses: 18 wrong grid points at 50 x 50 (worst relative error 0.18), while every crossing
// gave the same region. Each crossing now gives the explicit lists of the other side, names and
// all (a piece whose name does not hold it is renamed, "Hr"), and the grid finds no wrong point.
TEST(IncrementalRules, DeskDrawerFrontHorizonNames) {
  const auto m = mesh_builtin("desk");
  const PolygonId front = 93;
  ASSERT_EQ(m->scene.objects[size_t(m->scene.polygons[front].object)].name, "drawer-right-1");
  const SceneAdjacency adj(m->scene);
  const IncrementalUpdater up(m->scene, adj, m->tracer.get());
  const ExplicitBackprojector ex(m->scene, *m->tracer);
  long crossings = 0, renamed = 0, other_names = 0;
  for (const ReceiverRecord& rec : m->dm.receivers()) {
    if (rec.polygon != front) continue;
    const ReceiverMesh& mesh = *rec.mesh;
    auto at = [&](FaceHandle f) { return mesh.frame().to_3d(mesh.interior_point(f)); };
    testing::for_each_interior_edge(mesh, [&](EdgeHandle e, HalfedgeHandle, FaceHandle fa, FaceHandle fb) {
      for (int dir = 0; dir < 2; ++dir) {
        const FaceHandle f = dir ? fb : fa, g = dir ? fa : fb;
        const FaceBackprojection from = lists_of(ex.compute(rec.emitter, at(f))),
                                 want = lists_of(ex.compute(rec.emitter, at(g)));
        FaceBackprojection out;
        std::string rule;
        if (up.cross(from, mesh.generators(e), at(f), at(g), out, &rule, &rec.normal) != IncrementalUpdater::Result::Ok)
          continue;
        ++crossings;
        renamed += rule.find("Hr ") != std::string::npos;
        if (!(out == want)) {
          ++other_names;
          ADD_FAILURE() << "faces " << f.i << " -> " << g.i << " [" << rule << "]: " << out.text() << ", explicit "
                        << want.text();
        }
      }
    });
  }
  EXPECT_GT(crossings, 50);
  EXPECT_GT(renamed, 0);
  EXPECT_EQ(other_names, 0);
  const VerifyReport r = testing::verify_incremental(*m, 50, front);
  EXPECT_GT(r.grid_points, 0);
  EXPECT_EQ(r.grid_wrong_points, 0) << testing::describe_grid_wrong(r);
}

}  // namespace
}  // namespace penumbra

namespace penumbra {
namespace {

// Whether two consecutive elements of `bp` share no line: the explicit computation names each
// end of a chord along a receiver's horizon by the in-plane edge whose projection holds that end,
// which may be two different edges (one line from the plane), a form the update rules do not
// make (IncrementalUpdater::check: consecutive elements share exactly one line).
bool names_chord_ends_apart(const FaceBackprojection& bp, const Emitter& em) {
  auto lines = [&](const BpElement& e) -> std::array<std::pair<bool, int>, 2> {
    switch (e.type) {
      case BpElement::Type::EmitterVertex:
        return {{{true, em.prev(e.a)}, {true, e.a}}};
      case BpElement::Type::EmitterEdgeSceneEdge:
        return {{{true, e.a}, {false, e.b}}};
      default:
        return {{{false, e.a}, {false, e.b}}};
    }
  };
  for (int k = 0; k < bp.loops(); ++k)
    for (int i = bp.loop_begin(k); i < bp.loop_end[k]; ++i) {
      const int j = i + 1 < bp.loop_end[k] ? i + 1 : bp.loop_begin(k);
      int shared = 0;
      for (const auto& x : lines(bp.elements[size_t(i)]))
        for (const auto& y : lines(bp.elements[size_t(j)])) shared += x == y;
      if (shared != 1) return true;
    }
  return false;
}

// builtin:desk-chair, the non-emitter EV events at vertices on a receiver's own horizon ("Hv":
// the chair seat's sides): the chord's end passing v' takes the name of an in-plane edge whose
// projection holds it. The lists stayed with the old name, an edge whose projection no longer
// holds the piece (3 crossings gave (e650, e560) where the explicit lists name (e650, e562)).
// Every Hv crossing from the explicit lists gives the other side's explicit lists exactly, except
// where those name the chord's two ends by two different edges (same region, not expressible in
// the update's lists).
TEST(IncrementalRules, HorizonVertexEventsNameTheChordsEnd) {
  const auto m = mesh_builtin("desk-chair");
  const SceneAdjacency adj(m->scene);
  const IncrementalUpdater up(m->scene, adj, m->tracer.get());
  const ExplicitBackprojector ex(m->scene, *m->tracer);
  long hv = 0, exact = 0, apart = 0;
  for (const ReceiverRecord& rec : m->dm.receivers()) {
    const ReceiverMesh& mesh = *rec.mesh;
    const Emitter& em = m->scene.emitters[rec.emitter];
    std::vector<std::optional<FaceBackprojection>> lists(size_t(mesh.num_faces()));
    auto at = [&](FaceHandle f) { return mesh.frame().to_3d(mesh.interior_point(f)); };
    auto lists_at = [&](FaceHandle f) -> const FaceBackprojection& {
      if (!lists[size_t(f.i)]) lists[size_t(f.i)] = lists_of(ex.compute(rec.emitter, at(f)));
      return *lists[size_t(f.i)];
    };
    testing::for_each_interior_edge(mesh, [&](EdgeHandle e, HalfedgeHandle, FaceHandle fa, FaceHandle fb) {
      const GeneratorList& gens = mesh.generators(e);
      if (std::none_of(gens.begin(), gens.end(),
                       [](const Generator& g) { return g.type == SurfaceType::NonEmitterEV; }))
        return;
      for (int dir = 0; dir < 2; ++dir) {
        const FaceHandle f = dir ? fb : fa, g = dir ? fa : fb;
        FaceBackprojection out;
        std::string rule;
        if (up.cross(lists_at(f), gens, at(f), at(g), out, &rule, &rec.normal) != IncrementalUpdater::Result::Ok ||
            rule.find("Hv ") == std::string::npos)
          continue;
        ++hv;
        const FaceBackprojection& want = lists_at(g);
        if (out == want)
          ++exact;
        else if (names_chord_ends_apart(want, em))
          ++apart;
        else
          ADD_FAILURE() << "receiver " << rec.polygon << " faces " << f.i << " -> " << g.i << " [" << rule
                        << "]: " << out.text() << ", explicit " << want.text();
      }
    });
  }
  std::printf(
      "[ report   ] desk-chair: %ld Hv crossings, %ld exact, %ld where the explicit lists name a chord's ends apart\n",
      hv, exact, apart);
  EXPECT_GT(exact, 20);
}

}  // namespace
}  // namespace penumbra

// Incremental update rules (paper §4.1, Fig. 9) for crossings that used to fall back to the
// explicit computation, each checked against the explicit backprojection (the oracle) on both
// sides of every crossing of a shrunk builtin scene.
#include <gtest/gtest.h>

#include "face_bp_support.h"
#include "scene/builtin_parts.h"

namespace penumbra {
namespace {

// A desk of the builtin scenes (drawers, handles, monitor, lamp; no books), its front-left
// corner at (x, 2.6), alone on a floor under the light [x0, x1] x [y0, y1] at 2.79.
Scene desk_alone(const std::string& name, double x, double x0, double x1, double y0, double y1) {
  SceneBuilder b("test:" + name);
  const ObjectId floor = b.add_object("floor", RGB::Constant(0.8), false);
  b.add_polygon(floor, {{0, 0, 0}, {7, 0, 0}, {7, 5, 0}, {0, 5, 0}}, "floor");
  builtin::Parts p{b};
  p.xf = Eigen::Translation3d(x, 2.6, 0) * Eigen::Affine3d::Identity();
  builtin::add_desk(p, 3, false);
  builtin::add_ceiling_light(b, "light", x0, x1, y0, y1, 2.79, RGB::Constant(15.0));
  return b.build();
}

// builtin:2desks-2chairs' second desk under that scene's light: the drawer fronts' plane y = 2.6
// cuts the light, and the handles' edges along y are parallel to two light edges.
Scene one_desk_under_the_light() { return desk_alone("one-desk", 4.4, 2.9, 4.1, 2.3, 2.9); }

// builtin:desk's desk under that scene's light, which reaches over the drawers: the back faces of
// the drawer fronts (y = 2.62, flush against the pedestals' fronts) lie in a plane that cuts it.
Scene desk_over_its_drawers() { return desk_alone("desk-drawers", 1.8, 1.9, 2.9, 2.3, 2.8); }

// The incremental lists right on a 50 x 50 grid over every receiver: a crossing can give the
// explicit region at its own point and still name a piece by an edge whose line crosses the face
// (Eq. 1 is then wrong elsewhere in it), which cross_every_edge does not see.
void expect_grid_right(testing::MeshedScene& m, const char* name) {
  const VerifyReport r = testing::verify_incremental(m, 50);
  EXPECT_EQ(r.faces_complete, r.faces_checked) << name;
  EXPECT_EQ(r.grid_wrong_points, 0) << name << testing::describe_grid_wrong(r);
}

// Every crossing of `m` against the explicit lists on both sides: none wrong, each rule of
// `rules` among the splices of the crossings that give them; the traversal loses no face and
// falls back at most `most_fallbacks` times, and the lists are right on a grid.
void expect_rules_agree(testing::MeshedScene& m, const char* name, std::initializer_list<const char*> rules,
                        long most_fallbacks) {
  const testing::CrossingTally t = testing::cross_every_edge(m);
  t.print(name);
  EXPECT_EQ(t.wrong, 0) << name;
  for (const char* r : rules) EXPECT_GT(t.ok_using(r), 0) << name << ": " << r;
  long fallbacks = 0;
  EXPECT_EQ(testing::faces_lost_by_incremental(m, &fallbacks), 0) << name;
  EXPECT_LE(fallbacks, most_fallbacks) << name;
  std::printf("[ report   ] %s: %ld fallbacks\n", name, fallbacks);
  expect_grid_right(m, name);
}

// The drawer fronts are faces of closed solids whose plane cuts the light: past their horizon
// everything is hidden, and the handles' edges along y are parallel on the light's plane to two
// light edges and to each other. A splice that needs the crossing of two such lines (at
// infinity) takes the pair of their crossings with the horizon instead ("|H": P1, P2', P4, P4'
// at a handle's corner, a light corner or a handle edge sweeping over another's end; P5', a
// handle's corner entering a light edge's piece that runs to the horizon). Behind the drawer
// fronts, EEE crossings from empty lists stay empty where the scene's polygons cover all that
// could appear: a corner triangle a parallel line crosses ("P0x"), the strip between two coplanar
// edges ("Pe"). Every crossing agrees with the explicit lists on both sides, the traversal loses
// no face, and the fallbacks fall from 15 to 4 with the horizon pairs, to 1 with "P0x" and "Pe".
TEST(IncrementalFallbacks, DrawerFrontsOfOneDesk) {
  const auto m = testing::mesh_it(one_desk_under_the_light());
  // 15 fallbacks without the horizon pairs
  expect_rules_agree(*m, "one desk", {"P1 |H ", "P2' |H ", "P4 |H ", "P4' |H ", "P5' |H ", "Pe ", "P0x "}, 1);
}

// The back face of a drawer front is a face of a closed solid whose plane cuts the light, so its
// points see nothing behind that plane; a Fig. 8 event at a vertex of the drawer's front face
// (strictly behind the plane) has its triple point there and changes nothing ("Hb": the lists,
// empty, stay). Every crossing agrees with the explicit lists on both sides, the traversal loses
// no face, and the fallbacks fall from 10 to 4.
TEST(IncrementalFallbacks, EventsBehindADrawerBack) {
  const auto m = testing::mesh_it(desk_over_its_drawers());
  expect_rules_agree(*m, "desk over its drawers", {"Hb "}, 4);  // 10 without "Hb"
}

// builtin:cornell's blocks are as published, five faces open at the bottom: no polygon closes
// their footprints on the floor, so a D0 line into one was not derived. The footprint is the
// cycle of the block's bottom edges (boundary edges in the floor's plane); inside it the lists
// are empty ("D0"). The traces of the blocks' side planes beyond the footprints are crossed with
// the sides clipped at the floor's level ("F"). Every crossing agrees with the explicit lists on
// both sides, and the fallbacks fall from 6 to 3 with the footprints, to 1 with the clipping.
TEST(IncrementalFallbacks, FootprintsOfOpenBlocks) {
  MeshingOptions o;
  o.threads = 1;
  const auto m = testing::mesh_it(make_builtin_scene("cornell"), o);
  expect_rules_agree(*m, "cornell", {"D0 ", "F "}, 1);  // 6 without the open footprints, 3 without F's clipping
}

// A closed box resting on the floor, half under the square light: the planes of the box's sides
// cut the light, and their traces on the floor run on from the footprint's edges (face-fill
// fans, NonEmitterEV(-1, e, F)); crossing one, F is seen edge-on and its two chains swap
// (cross_face_plane). F's bottom vertices lie at the floor's level, so they project to infinity
// (F' is a half-strip, clipped there). Every crossing agrees with the explicit lists on both
// sides, and the traversal needs no explicit fallback.
TEST(IncrementalFallbacks, SidesOfABoxOnTheFloorSeenEdgeOn) {
  SceneBuilder b = testing::floor_and_square_light("test:box-on-floor");
  builtin::Parts p{b};
  p.box(p.object("box", RGB::Constant(0.5)), Vec3(0.2, 0.35, 0.0), Vec3(0.7, 0.8, 0.5));
  const auto m = testing::mesh_it(b.build());
  expect_rules_agree(*m, "box on the floor", {"F "}, 0);
}

// builtin:desk-chair's chair seat, back bar and back (builtin_parts.cpp add_chair) alone on a
// floor under that scene's light. The seat's and back's sides are subdivided, so each is a chain of collinear edges
// joined at straight vertices, and the explicit lists name the two ends of one boundary piece along it by different
// edges of the chain: the pieces take one name before the splices ("Cn") and each end the explicit name after; a line
// sweeping over a straight vertex changes no region ("C"). Every crossing agrees with the explicit lists on both sides,
// the traversal loses no face, and the fallbacks fall from 4 to 3, to 1 with the start taken outside the back bar's
// footprint and faces seen edge-on clipped at the point's level.
TEST(IncrementalFallbacks, CollinearEdgesOfAChair) {
  SceneBuilder b("test:chair");
  const ObjectId floor = b.add_object("floor", RGB::Constant(0.8), false);
  b.add_polygon(floor, {{0, 0, 0}, {5, 0, 0}, {5, 4, 0}, {0, 4, 0}}, "floor");
  builtin::Parts p{b};
  p.xf = Eigen::Translation3d(2.5, 2.15, 0) * Eigen::AngleAxisd(-12 * M_PI / 180, Vec3::UnitZ());
  const RGB fabric(0.2, 0.25, 0.45), grey(0.4, 0.4, 0.42);
  p.sheared(p.object("chair-seat", fabric), -0.23, 0.23, -0.22, 0.24, 0.42, 0.48, 0, 0, 0.02, 2, 2, 1);
  p.sheared(p.object("chair-back-bar", grey), -0.03, 0.03, -0.19, -0.16, 0.48, 0.58, 0, -0.06);
  p.sheared(p.object("chair-back", fabric), -0.2, 0.2, -0.27, -0.20, 0.58, 1.0, 0, -0.08, 0, 2, 1, 2);
  builtin::add_ceiling_light(b, "light", 1.9, 2.9, 2.3, 2.8, 2.79, RGB::Constant(15.0));
  const auto m = testing::mesh_it(b.build());
  expect_rules_agree(*m, "chair", {"Cn ", "C "}, 1);
}

// A chimney on the floor, open at its top as well as its bottom: its bottom edges form a cycle in
// the floor's plane, but light comes down the shaft, so that cycle is no closed footprint; the
// D0 rule must not give empty lists inside it.
Scene chimney(double x0, double x1, double h) {
  SceneBuilder b = testing::floor_and_square_light("test:chimney");
  const ObjectId o = b.add_object("chimney", RGB::Constant(0.5), false);
  b.add_polygon(o, {{x0, x0, 0}, {x1, x0, 0}, {x1, x0, h}, {x0, x0, h}}, "front");
  b.add_polygon(o, {{x1, x0, 0}, {x1, x1, 0}, {x1, x1, h}, {x1, x0, h}}, "right");
  b.add_polygon(o, {{x1, x1, 0}, {x0, x1, 0}, {x0, x1, h}, {x1, x1, h}}, "back");
  b.add_polygon(o, {{x0, x1, 0}, {x0, x0, 0}, {x0, x0, h}, {x0, x1, h}}, "left");
  return b.build();
}

TEST(IncrementalFallbacks, NoFootprintInsideAnOpenChimney) {
  const auto narrow = testing::mesh_it(chimney(0.45, 0.55, 1.5));
  expect_rules_agree(*narrow, "narrow chimney", {}, 5);  // no rule derives the shaft yet (17 before)
  const auto wide = testing::mesh_it(chimney(0.3, 0.7, 1.0));
  expect_rules_agree(*wide, "wide chimney", {}, 5);  // 7 before
}

}  // namespace
}  // namespace penumbra

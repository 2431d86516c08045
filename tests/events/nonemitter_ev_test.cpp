// Non-emitter EV surfaces (paper §3.2.2): identification (support tests, the plane cutting the
// emitter, faces seen edge-on, vertices resting on another object), the visible parts cast onto
// the receivers checked against the geometry, completeness against the explicit backprojection
// (the verifier's oracle), and the incremental update across the new edges (Fig. 9a) against the
// explicit lists on both sides.
#include <gtest/gtest.h>

#include "../backprojection/face_bp_support.h"
#include "backprojection/classify.h"
#include "backprojection/explicit.h"
#include "backprojection/verifier.h"
#include "events/contacts.h"
#include "events/nonemitter_ev.h"
#include "robustness/robustness_support.h"
#include "scene/builtin.h"

namespace penumbra {
namespace {

// Two horizontal plates at two heights under the unit-square light: the upper plate's corners
// pass over the lower plate's edges (and back) inside the light. Axis-aligned, so no two edges
// are skew (no E_eEE or EEE events) and D0 + emitter EV + non-emitter EV make the mesh complete.
Scene two_plates_scene() {
  SceneBuilder b = testing::floor_and_square_light("test:two-plates");
  const ObjectId up = b.add_object("upper", RGB::Constant(0.5), false);
  b.add_polygon(up, {{0.30, 0.25, 1.3}, {0.62, 0.25, 1.3}, {0.62, 0.55, 1.3}, {0.30, 0.55, 1.3}}, "upper");
  const ObjectId lo = b.add_object("lower", RGB::Constant(0.5), false);
  b.add_polygon(lo, {{0.45, 0.40, 0.9}, {0.85, 0.40, 0.9}, {0.85, 0.80, 0.9}, {0.45, 0.80, 0.9}}, "lower");
  return b.build();
}

// The same plates rotated about the vertical (by different angles) and the lower one tilted:
// no two edges parallel, so each non-emitter EV event is a proper triple point (E_eEE events
// between the plates' skew edges exist too; the crossing test below does not need them).
Scene skew_plates_scene() {
  SceneBuilder b = testing::floor_and_square_light("test:skew-plates");
  const ObjectId up = b.add_object("upper", RGB::Constant(0.5), false);
  std::vector<Vec3> u = {{0.30, 0.25, 1.3}, {0.62, 0.25, 1.3}, {0.62, 0.55, 1.3}, {0.30, 0.55, 1.3}};
  for (Vec3& p : u) p = testing::rot_z(p, 0.46, 0.4, 0.35);
  b.add_polygon(up, u, "upper");
  const ObjectId lo = b.add_object("lower", RGB::Constant(0.5), false);
  std::vector<Vec3> l = {{0.45, 0.40, 0.9}, {0.85, 0.40, 0.9}, {0.85, 0.80, 0.9}, {0.45, 0.80, 0.9}};
  for (Vec3& p : l) p = testing::rot_z(p, 0.65, 0.6, -0.2), p.z() += 0.15 * (p.x() - 0.65) + 0.1 * (p.y() - 0.6);
  b.add_polygon(lo, l, "lower");
  return b.build();
}

std::unique_ptr<testing::MeshedScene> mesh_with(Scene scene, bool nonemitter) {
  MeshingOptions o;
  o.threads = 1;
  o.nonemitter_ev = nonemitter;
  return testing::mesh_it(std::move(scene), o);
}

// Does the point x of a mesh edge lie on the surface of its generator (v, e): is there a point of
// e and a point of the emitter polygon on the line from x through v, with v and e between x and
// the emitter? Independent of the wedge construction: closest points of lines, then the emitter
// test by half-planes (the light is convex).
bool on_surface(const Scene& scene, EmitterId k, VertexId v, EdgeId e, const Vec3& x, double tol) {
  const Emitter& em = scene.emitters[k];
  const Vec3 pv = scene.vertices[v];
  const Vec3 a = scene.vertices[scene.edges[e].v0], b = scene.vertices[scene.edges[e].v1];
  const Vec3 r = (pv - x).normalized();  // from x towards v and on to the emitter
  // The point of e's segment nearest to the line x + s r.
  const Vec3 d = b - a, w0 = a - x;
  const double A = d.dot(d), B = d.dot(r), C = r.dot(r), D = d.dot(w0), E = r.dot(w0);
  const double den = A * C - B * B;
  if (std::abs(den) < 1e-18) return false;
  const double t = std::clamp((B * E - C * D) / den, 0.0, 1.0);
  const Vec3 pe = a + t * d;
  const double s_e = (pe - x).dot(r);
  if ((pe - (x + s_e * r)).norm() > tol || s_e <= 0) return false;
  // Where the line reaches the emitter plane, beyond both features.
  const double hx = em.normal.dot(x) - em.offset, hr = em.normal.dot(r);
  if (hr >= 0) return false;
  const double s_em = -hx / hr;
  if (s_em < std::max(s_e, (pv - x).norm()) - tol) return false;
  const Vec3 q = x + s_em * r;
  const int m = int(em.vertices.size());
  for (int i = 0; i < m; ++i) {
    const Vec3 &p0 = em.vertices[i], &p1 = em.vertices[(i + 1) % m];
    if ((p1 - p0).cross(q - p0).dot(em.normal) < -tol) return false;
  }
  return true;
}

TEST(NonEmitterEv, TwoPlatesCompleteAndEdgesOnTheirSurfaces) {
  const auto without = mesh_with(two_plates_scene(), false);
  const auto with = mesh_with(two_plates_scene(), true);
  EXPECT_EQ(without->mesh_stats.wedges_nonemitter_ev, 0);
  EXPECT_GT(with->mesh_stats.wedges_nonemitter_ev, 0);
  EXPECT_GT(with->mesh_stats.nonemitter_ev_segments, 0);
  EXPECT_GT(with->mesh_stats.nonemitter_ev_edges_examined, 0);
  const VerifyReport r0 = testing::verify_explicit(*without), r1 = testing::verify_explicit(*with);
  EXPECT_LT(r0.faces_complete, r0.faces_checked) << "the scene needs non-emitter EV events";
  EXPECT_EQ(r1.faces_complete, r1.faces_checked);
  EXPECT_LE(r1.worst_relative_error, 1e-6);
  // Every non-emitter EV edge of the floor lies on its generator's surface (at its midpoint).
  const Scene& scene = with->scene;
  int checked = 0;
  for (const ReceiverRecord& rec : with->dm.receivers()) {
    const ReceiverMesh& mesh = *rec.mesh;
    for (int ei = 0; ei < mesh.num_edges(); ++ei) {
      const HalfedgeHandle h = mesh.halfedge(EdgeHandle(ei));
      for (const Generator& g : mesh.generators(EdgeHandle(ei))) {
        if (g.type != SurfaceType::NonEmitterEV) continue;
        const Vec3 x = mesh.frame().to_3d(mesh.curve(h).point_at(0.5));
        EXPECT_TRUE(on_surface(scene, rec.emitter, g.ids[0], g.ids[1], x, 1e-7)) << "v" << g.ids[0] << " e" << g.ids[1];
        ++checked;
      }
    }
  }
  EXPECT_GT(checked, 4);
}

// Fig. 9(a): every mesh edge with one non-emitter EV generator, crossed in both directions from
// the explicit lists just on one side, gives the explicit lists just on the other.
TEST(NonEmitterEv, IncrementalUpdateAcrossEdgesAgreesWithExplicit) {
  const auto m = mesh_with(skew_plates_scene(), true);
  const SceneAdjacency adj(m->scene);
  const IncrementalUpdater up(m->scene, adj);
  const ExplicitBackprojector ex(m->scene, *m->tracer);
  int crossings = 0, agree = 0;
  for (const ReceiverRecord& rec : m->dm.receivers()) {
    const ReceiverMesh& mesh = *rec.mesh;
    for (int e = 0; e < mesh.num_edges(); ++e) {
      const HalfedgeHandle h = mesh.halfedge(EdgeHandle(e));
      const FaceHandle fa = mesh.face(h), fb = mesh.neighbour(h);
      if (fa == fb || fa == mesh.unbounded_face() || fb == mesh.unbounded_face()) continue;
      const GeneratorList& gens = mesh.generators(EdgeHandle(e));
      if (gens.size() != 1 || gens[0].type != SurfaceType::NonEmitterEV) continue;
      // Points just either side of the edge's midpoint: the explicit lists there differ by this
      // event alone (faces elsewhere may miss the E_eEE events of this scene).
      const Curve& cv = mesh.curve(h);
      const Vec2 x = cv.point_at(0.5), t = (cv.point_at(0.5 + 1e-3) - cv.point_at(0.5 - 1e-3)).normalized();
      const Vec2 off = 1e-6 * Vec2(-t.y(), t.x());
      const Vec3 qa = mesh.frame().to_3d(x + off), qb = mesh.frame().to_3d(x - off);
      const FaceBackprojection la = lists_of(ex.compute(rec.emitter, qa)), lb = lists_of(ex.compute(rec.emitter, qb));
      if (la == lb) continue;
      for (int dir = 0; dir < 2; ++dir) {
        FaceBackprojection out;
        std::string rule;
        const auto r = dir == 0 ? up.cross(la, gens, qa, qb, out, &rule) : up.cross(lb, gens, qb, qa, out, &rule);
        const FaceBackprojection& want = dir == 0 ? lb : la;
        ++crossings;
        EXPECT_EQ(int(r), int(IncrementalUpdater::Result::Ok))
            << "edge " << e << " v" << gens[0].ids[0] << " e" << gens[0].ids[1] << " from " << (dir ? lb : la).text()
            << " to " << want.text();
        if (r == IncrementalUpdater::Result::Ok) {
          EXPECT_EQ(out.text(), want.text()) << "rule " << rule;
          agree += out.text() == want.text();
        }
      }
    }
  }
  EXPECT_GT(crossings, 4);
  std::printf("non-emitter EV crossings: %d, agreeing with explicit: %d\n", crossings, agree);
}

// A box resting on the floor: lines from the light through its bottom corners go into the floor,
// so no non-emitter EV wedge has a bottom corner; a plate floating above it gives events whose
// wedges all have their plane cutting the light.
TEST(NonEmitterEv, VerticesRestingOnAnotherObjectGiveNoWedge) {
  SceneBuilder b = testing::floor_and_square_light("test:resting-box");
  const ObjectId box = b.add_object("box", RGB::Constant(0.5), false);
  Vec3 c[8];
  for (int i = 0; i < 8; ++i) c[i] = Vec3((i & 1) ? 0.7 : 0.35, (i & 2) ? 0.65 : 0.3, (i & 4) ? 0.4 : 0.0);
  b.add_hexahedron(box, c, "box");
  const ObjectId plate = b.add_object("plate", RGB::Constant(0.5), false);
  b.add_polygon(plate, {{0.2, 0.2, 1.2}, {0.55, 0.2, 1.2}, {0.55, 0.5, 1.2}, {0.2, 0.5, 1.2}}, "plate");
  const Scene scene = b.build();
  const SceneAdjacency adj(scene);
  const VoxelGrid grid(scene);
  NonEmitterEvCounts counts;
  const std::vector<Wedge> ws = nonemitter_ev_wedges(scene, adj, &grid, 0, 0, &counts);
  EXPECT_GT(ws.size(), 0u);
  EXPECT_EQ(counts.surfaces, long(ws.size()));
  const Emitter& em = scene.emitters[0];
  for (const Wedge& w : ws) {
    // The fans of a face seen edge-on (from a chord end through the face's edges) may pass
    // through the box's bottom edges: their rays meet the floor there, a contact, not an event.
    if (!w.from_point) EXPECT_GT(w.blk_a.z(), 1e-9) << "a wedge through a corner resting on the floor";
    if (w.from_point) {
      const PolygonId f = w.generator.ids[2];
      ASSERT_GE(f, 0);
      EXPECT_NEAR(std::abs(w.normal.dot(scene.polygons[f].normal)), 1, 1e-12) << "a fan in its face's plane";
    }
    double lo = INFINITY, hi = -INFINITY;
    for (const Vec3& s : em.vertices)
      lo = std::min(lo, w.normal.dot(s) - w.offset), hi = std::max(hi, w.normal.dot(s) - w.offset);
    EXPECT_TRUE(lo < 0 && hi > 0) << "the plane must cut the emitter";
    EXPECT_NEAR(w.normal.dot(w.blk_a) - w.offset, 0, 1e-12);
    EXPECT_NEAR(em.normal.dot(w.gen_a) - em.offset, 0, 1e-9);  // origins on the emitter
    EXPECT_NEAR(em.normal.dot(w.gen_b) - em.offset, 0, 1e-9);
  }
  // With and without the grid the same wedges (the grid only prunes).
  const std::vector<Wedge> all = nonemitter_ev_wedges(scene, adj, nullptr, 0, 0, nullptr);
  ASSERT_EQ(all.size(), ws.size());
  for (size_t i = 0; i < ws.size(); ++i) EXPECT_EQ(all[i].generator, ws[i].generator);
}

// The line through v parallel to e meets the emitter chord (the "pole": there the line through v
// meets e at infinity), so the chord is cut in two there. Its t is never evaluated at the pole:
// a rounded pole gave a huge t of the wrong sign when the scene lay 1e4 sizes from the origin,
// and two extra wedges there (builtin:cornell's blocks). The wedges must not depend on where the
// scene lies: the same generators, and origins that map onto each other.
TEST(NonEmitterEv, WedgesInvariantUnderTranslationWithPoleInTheChord) {
  SceneBuilder b = testing::floor_and_square_light("test:two-tall-boxes");
  for (int k = 0; k < 2; ++k) {
    const ObjectId box = b.add_object(k ? "box1" : "box0", RGB::Constant(0.5), false);
    Vec3 c[8];
    for (int i = 0; i < 8; ++i)
      c[i] = testing::rot_z(Vec3((i & 1) ? 0.25 : 0.0, (i & 2) ? 0.2 : 0.0, (i & 4) ? (k ? 0.9 : 0.6) : 0.0), 0.1, 0.1,
                            k ? 0.5 : -0.3) +
             Vec3(k ? 0.55 : 0.15, k ? 0.45 : 0.2, 0);
    b.add_hexahedron(box, c, k ? "box1" : "box0");
  }
  const Scene base = b.build();
  for (const char* name : {"base", "cornell"}) {
    const Scene s0 = std::string(name) == "base" ? base : make_builtin_scene("cornell");
    const double size = s0.bounds().extent();
    for (double far : {1e3, 1e4}) {
      SCOPED_TRACE(std::string(name) + " moved " + std::to_string(far) + " sizes");
      const Vec3 shift = Vec3(0.6, -0.48, 0.64) * far * size;
      const Scene s1 = testing::transformed_scene(s0, Eigen::Affine3d(Eigen::Translation3d(shift)));
      const SceneAdjacency a0(s0), a1(s1);
      const VoxelGrid g0(s0), g1(s1);
      const std::vector<Wedge> w0 = nonemitter_ev_wedges(s0, a0, &g0, 0, 0, nullptr);
      const std::vector<Wedge> w1 = nonemitter_ev_wedges(s1, a1, &g1, 0, 0, nullptr);
      ASSERT_EQ(w0.size(), w1.size());
      EXPECT_GT(w0.size(), 0u);
      for (size_t i = 0; i < w0.size(); ++i) {
        EXPECT_EQ(w0[i].generator, w1[i].generator);
        EXPECT_LE((w1[i].gen_a - shift - w0[i].gen_a).norm(), 1e-6 * size);
        EXPECT_LE((w1[i].gen_b - shift - w0[i].gen_b).norm(), 1e-6 * size);
      }
    }
  }
}

// A slab (a desk top) wider than the light, whose front face's plane y = 0.5 cuts it: seen from
// the floor in front of that plane the shadow's boundary is the slab's top front edge, behind it
// the bottom front edge; both project onto one line from the plane itself. Under the middle of
// the slab no corner's ray lands (the corners project outside the light), so the floor needs the
// fans from the chord's ends through the face (builtin:desk-chair had one face straddling the
// plane there, and its incremental lists were carried across a light edge into a face that
// claimed a shadow where the whole light is seen). The oracle: the explicit backprojection at
// points of every face, with the per-face lists and with the incremental ones.
TEST(NonEmitterEv, FaceSeenEdgeOnSplitsTheFloorUnderItsMiddle) {
  SceneBuilder b = testing::floor_and_square_light("test:slab");
  const ObjectId slab = b.add_object("slab", RGB::Constant(0.5), false);
  b.add_box(slab, Vec3(-0.4, 0.5, 0.71), Vec3(1.4, 1.2, 0.74), "slab");
  const auto m = mesh_with(b.build(), true);
  // A mesh edge of the floor on the plane y = 0.5 below the slab's middle.
  const ReceiverRecord* floor = m->dm.find(0, 0);
  ASSERT_NE(floor, nullptr);
  bool found = false;
  for (int ei = 0; ei < floor->mesh->num_edges(); ++ei) {
    const Vec3 x = floor->mesh->frame().to_3d(floor->mesh->curve(floor->mesh->halfedge(EdgeHandle(ei))).point_at(0.5));
    if (std::abs(x.y() - 0.5) < 1e-9 && x.x() > 0.3 && x.x() < 0.7) found = true;
  }
  EXPECT_TRUE(found) << "no floor edge on the face's plane under the slab's middle";
  const VerifyReport r = testing::verify_explicit(*m);
  EXPECT_EQ(r.faces_complete, r.faces_checked);
  const MeshBackprojections inc = compute_backprojections(m->dm, *m->tracer, BpMethod::Incremental, 1, nullptr);
  VerifyOptions vo;
  vo.points_per_face = 4;
  vo.threads = 1;
  const VerifyReport ri = verify_backprojections(m->dm, inc, *m->tracer, vo);
  EXPECT_EQ(ri.faces_complete, ri.faces_checked);
}

// The chair of builtin:desk-chair cut down to its seat, one back post and the back, over the
// floor under the ceiling light: the plane of the post's side face cuts the light, and seen from
// the floor behind the chair the post shows between the seat and the back, through a window whose
// ends are where the seat's and the back's edges pierce that plane. Every ray from the chord's
// ends or through the post's corners is hidden by the seat or the back, so the face-plane event
// on the floor (the post's silhouette passing from one of its parallel edges to the other) comes
// only from the rays through the window's ends: without them it had a gap there, with faces whose
// lists name the wrong edge and miss a sliver (6.7 % of the irradiance in desk-chair). The
// oracle: the explicit backprojection at points of every face.
// Polygons `floor` of builtin scene `name` as one floor object, the named objects whole, and the
// scene's lights.
Scene part_of_builtin(const std::string& name, const std::vector<PolygonId>& floor,
                      const std::vector<std::string>& objects) {
  const Scene full = make_builtin_scene(name);
  SceneBuilder b("test:part-of-" + name);
  auto copy = [&](ObjectId o, const std::vector<PolygonId>& polygons) {
    for (PolygonId p : polygons) {
      std::vector<Vec3> vs;
      for (VertexId v : full.polygons[p].vertices) vs.push_back(full.vertices[v]);
      b.add_polygon(o, vs, "");
    }
  };
  copy(b.add_object("floor", RGB::Constant(0.8), false), floor);
  for (const std::string& n : objects)
    for (ObjectId o = 0; o < ObjectId(full.objects.size()); ++o)
      if (full.objects[o].name == n) {  // the first of that name
        copy(b.add_object(n, RGB::Constant(0.5), false), full.objects[o].polygons);
        break;
      }
  for (const Emitter& e : full.emitters) b.add_emitter(e.name, e.vertices, e.radiance, e.name);
  return b.build();
}

// Every face's stored list equals the explicit one, and the irradiance is exact; the message
// names each incomplete face.
void expect_every_face_complete(const VerifyReport& r) {
  std::string bad;
  for (const IncompleteFace& f : r.incomplete)
    bad += "\n  receiver " + std::to_string(f.polygon) + ": stored " + f.stored + ", explicit " + f.expected;
  EXPECT_EQ(r.faces_complete, r.faces_checked) << bad;
  EXPECT_LE(r.worst_relative_error, r.tolerance);
}

// The seat, the post at x ~ 2.45 (the first back bar) and the back of desk-chair's chair.
Scene chair_post_scene() {
  return part_of_builtin("desk-chair", {9, 10}, {"chair-seat", "chair-back-bar", "chair-back"});
}

TEST(NonEmitterEv, FacePlaneSeenThroughAWindowBetweenOccluders) {
  const auto m = mesh_with(chair_post_scene(), true);
  expect_every_face_complete(testing::verify_explicit(*m));
}

// The same slab under a sheared light, the parallelogram (0,0) (1,1) (1,0) (0,-1) at z = 2,
// with its front face in the plane x = 0.5, which cuts the light's edges (0,0)-(1,1) and
// (1,0)-(0,-1) at their midpoints, the chord from (0.5,-0.5) to (0.5,0.5). Ordered along the
// plane's line by the crossing edges' start vertices instead of by the crossings themselves,
// the two ends tie (both start vertices have y = 0) and the chord was dropped: no fans, and the
// floor under the slab's middle lacked the face-plane event. The oracle: the explicit
// backprojection at points of every face and on a grid over the floor.
TEST(NonEmitterEv, FaceSeenEdgeOnUnderAShearedLight) {
  SceneBuilder b("test:slab-sheared-light");
  const ObjectId floor = b.add_object("floor", RGB::Constant(0.8), false);
  b.add_polygon(floor, {{-6, -6, 0}, {7, -6, 0}, {7, 7, 0}, {-6, 7, 0}}, "floor");
  b.add_emitter("light", {{0, 0, 2}, {1, 1, 2}, {1, 0, 2}, {0, -1, 2}}, RGB::Constant(10), "light");
  b.add_box(b.add_object("slab", RGB::Constant(0.5), false), Vec3(0.5, -1.6, 0.71), Vec3(1.2, 1.6, 0.74), "slab");
  const auto m = mesh_with(b.build(), true);
  ASSERT_LT(m->scene.emitters[0].normal.z(), 0);
  const ReceiverRecord* fl = m->dm.find(0, 0);
  ASSERT_NE(fl, nullptr);
  bool found = false;  // a floor edge on the plane x = 0.5 under the slab's middle
  for (int ei = 0; ei < fl->mesh->num_edges(); ++ei) {
    const Vec3 x = fl->mesh->frame().to_3d(fl->mesh->curve(fl->mesh->halfedge(EdgeHandle(ei))).point_at(0.5));
    if (std::abs(x.x() - 0.5) < 1e-9 && std::abs(x.y()) < 0.3) found = true;
  }
  EXPECT_TRUE(found) << "no floor edge on the face's plane under the slab's middle";
  const VerifyReport r = testing::verify_explicit(*m, 60, 0);
  EXPECT_EQ(r.grid_wrong_points, 0) << testing::describe_grid_wrong(r);
  expect_every_face_complete(r);
}

// A small vertical plate high under the light, in the plane y = 0.5 that cuts the light, and far
// below it two horizontal plates crossing that plane with a narrow slot between them, over a
// floor just wider than the light. Seen from the floor under the slot the high plate shows only
// through the slot, a window whose ends are where the plates' edges pierce the plane, far below
// the face: the rays from the chord's middle through the face reach them, but every ray from a
// chord end through a corner of the face leaves the scene through a side above z = 1.1. The
// fans through those points must be cast (the region of the rays from the chord through the
// face, out to the scene's bounds, is held by the section of the face's plane by the scene's
// box, not by those rays' exit points); without them 3 floor faces under the slot named the
// wrong edges (8e-4 error). Oracles: the piercing points computed here, and the explicit
// backprojection at points of every face.
TEST(NonEmitterEv, FacePlaneFansThroughPointsFarBelowTheFace) {
  SceneBuilder b("test:fan-far-below");
  const ObjectId floor = b.add_object("floor", RGB::Constant(0.8), false);
  b.add_polygon(floor, {{-1, -1, 0}, {2, -1, 0}, {2, 2, 0}, {-1, 2, 0}}, "floor");
  b.add_emitter("light", {{0, 0, 2}, {0, 1, 2}, {1, 1, 2}, {1, 0, 2}}, RGB::Constant(10), "light");
  const ObjectId high = b.add_object("high", RGB::Constant(0.5), false);
  b.add_polygon(high, {{0.45, 0.5, 1.8}, {0.55, 0.5, 1.8}, {0.55, 0.5, 1.9}, {0.45, 0.5, 1.9}}, "high");
  const ObjectId low = b.add_object("low", RGB::Constant(0.5), false);
  b.add_polygon(low, {{0.2, 0.4, 0.6}, {0.495, 0.4, 0.6}, {0.495, 0.6, 0.6}, {0.2, 0.6, 0.6}}, "low");
  b.add_polygon(low, {{0.505, 0.4, 0.6}, {0.8, 0.4, 0.6}, {0.8, 0.6, 0.6}, {0.505, 0.6, 0.6}}, "low");
  const Scene scene = b.build();
  const PolygonId f = scene.objects[high].polygons[0];
  const SceneAdjacency adj(scene);
  const VoxelGrid grid(scene);
  const std::vector<Wedge> ws = nonemitter_ev_wedges(scene, adj, &grid, 0, 0, nullptr);
  for (const Vec3& o : {Vec3(0.495, 0.5, 0.6), Vec3(0.505, 0.5, 0.6)}) {
    bool fan = false;
    for (const Wedge& w : ws)
      fan |= w.generator.ids[2] == f && !w.from_point && (w.blk_a - o).norm() < 1e-12 && (w.blk_b - o).norm() < 1e-12;
    EXPECT_TRUE(fan) << "no face-plane fan through (" << o.x() << ", " << o.y() << ", " << o.z() << ")";
  }
  const auto m = mesh_with(Scene(scene), true);
  expect_every_face_complete(testing::verify_explicit(*m));
}

// A vertex of one object resting on another's edge (T-contact): a leg of 2desks-2chairs' chair
// base ends on the side of the hub, so the two objects' outline has a corner at the leg's end
// that neither has alone; the support test at that vertex, on the leg alone, rejects its EV
// wedges. In the full scene the floor beside the hub missed the event (worst face 5.24 relative
// error; 6384 / 6389 faces complete before, 6403 / 6404 after). This cut-down scene is complete
// with or without the resting flags (it does not reproduce the full scene's failure): it checks
// that the T-contact is found and that its extra wedges leave every face exact. Oracle: the
// explicit backprojection at points of every face.
TEST(NonEmitterEv, VertexRestingOnAnotherObjectsEdge) {
  const Scene scene = part_of_builtin("2desks-2chairs", {4}, {"chair0/chair-hub", "chair0/chair-leg-4"});
  const SceneAdjacency adj(scene);
  const VoxelGrid grid(scene);
  const std::vector<char> resting = vertices_resting_on_edges(scene, adj, grid, 1e-7 * scene.bounds().extent());
  EXPECT_GT(std::count(resting.begin(), resting.end(), 1), 0);
  const auto m = mesh_with(Scene(scene), true);
  expect_every_face_complete(testing::verify_explicit(*m));
}

// The other chair's hub and the leg whose end face lies flush on the hub's side face (p488 of
// 2desks-2chairs), over the floor polygon beside them. The leg's bottom corner v rests on the
// hub's bottom edge, and the plane of the light edge E1 and v cuts the hub's side face along a
// ray of the wedge (E1, v) from v towards the light: that cut ends at v, the centre of the
// wedge's rays, where the ray parameter is 0 / 0, and its rounding spread it as a contact over
// the rays that pass v freely. The wedge gave no segment, and one floor face kept e980' (the
// hub's bottom edge) over a part where the light's corner is bounded by e1045' alone (0.068
// relative error, the only face 2desks-2chairs' explicit lists left incomplete). Oracle: the
// explicit backprojection at points of every face.
TEST(NonEmitterEv, CutEndingAtTheRestingVertexRunsAlongOneRay) {
  const auto m = mesh_with(part_of_builtin("2desks-2chairs", {6}, {"chair1/chair-hub", "chair1/chair-leg-2"}), true);
  expect_every_face_complete(testing::verify_explicit(*m));
}

// The first desk's top under the larger light of builtin:2desks-src2, with its monitor (base,
// neck, screen) and the lamp's head. The base's front top edge and the screen's bottom edge are
// parallel: seen from a point of their plane both project onto one line, and the light island
// between them on the desk top ends where the projections of the neck's and the lamp head's edges
// piercing that plane cross it (EEE {base edge, screen edge, x}, the fans from the light's chord
// through the piercing points). Without those fans a desk-top face held a wrong part its four
// checked points missed (1242 of 40000 points of a 200 x 200 grid over it, 0.094 error). Oracle:
// the explicit backprojection at the centres of a 120 x 120 grid over the desk top.
TEST(NonEmitterEv, CoplanarPairFansThroughPiercingEdges) {
  const auto m = mesh_with(
      part_of_builtin("2desks-src2", {22},
                      {"desk0/monitor-base", "desk0/monitor-neck", "desk0/monitor-screen", "desk0/lamp-head"}),
      true);
  int fans = 0;
  for (const ReceiverRecord& rec : m->dm.receivers())
    for (int ei = 0; ei < rec.mesh->num_edges(); ++ei)
      for (const Generator& g : rec.mesh->generators(EdgeHandle(ei))) fans += g.type == SurfaceType::EEE;
  EXPECT_GT(fans, 0);
  const VerifyReport r = testing::verify_explicit(*m, 120, 0);  // polygon 0: the desk top
  EXPECT_GT(r.grid_points, 5000);
  EXPECT_EQ(r.grid_wrong_points, 0) << testing::describe_grid_wrong(r);
  expect_every_face_complete(r);
}

// The light vertex V0 = (0, 0, 2) on a wall (the plane x + y = 0, reaching above the light)
// and a plate below the wall whose edges cross the wall's plane, so the rays of an
// emitter-vertex x edge wedge (V0, e) include the one along the wall: the wall's cut, clipped to
// the wedge's cone, ends at V0, the centre of its rays, where the ray parameter is 0 / 0 (the
// emitter-edge x vertex case of CutEndingAtTheRestingVertexRunsAlongOneRay at the light's
// vertex). Oracle: the explicit backprojection at the centres of a dense grid per receiver.
Scene light_corner_on_a_wall_scene() {
  SceneBuilder b = testing::floor_and_square_light("test:light-corner-on-a-wall");
  const ObjectId wall = b.add_object("wall", RGB::Constant(0.5), true);
  b.add_polygon(wall, {{-0.8, 0.8, 0.6}, {0.8, -0.8, 0.6}, {0.8, -0.8, 2.5}, {-0.8, 0.8, 2.5}}, "wall");
  const ObjectId plate = b.add_object("plate", RGB::Constant(0.5), false);
  b.add_polygon(plate, {{-0.25, -0.05, 0.4}, {0.3, -0.15, 0.4}, {0.35, 0.3, 0.4}, {-0.1, 0.35, 0.4}}, "plate");
  return b.build();
}

TEST(NonEmitterEv, CutEndingAtTheLightVertexRunsAlongOneRay) {
  const auto m = mesh_with(light_corner_on_a_wall_scene(), true);
  const VerifyReport r = testing::verify_explicit(*m, 40);
  EXPECT_EQ(r.grid_wrong_points, 0) << testing::describe_grid_wrong(r);
  expect_every_face_complete(r);
}

// On builtin scenes with the explicit lists per face, non-emitter EV events make fewer faces
// incomplete (the faces themselves, not the incremental propagation).
TEST(NonEmitterEv, BuiltinScenesBecomeMoreComplete) {
  for (const char* name : {"table", "cornell"}) {
    const auto without = mesh_with(make_builtin_scene(name), false);
    const auto with = mesh_with(make_builtin_scene(name), true);
    const VerifyReport r0 = testing::verify_explicit(*without), r1 = testing::verify_explicit(*with);
    const long bad0 = r0.faces_checked - r0.faces_complete, bad1 = r1.faces_checked - r1.faces_complete;
    std::printf("%s: incomplete faces %ld/%ld without non-emitter EV, %ld/%ld with\n", name, bad0, r0.faces_checked,
                bad1, r1.faces_checked);
    EXPECT_LT(2 * bad1, bad0) << name;
  }
}

}  // namespace
}  // namespace penumbra

// Backprojections of mesh faces (paper §4.1): instance evaluation against the explicit oracle, each
// incremental update rule (the triple-point splices of incremental.cpp, Figs. 7 and 8) across
// real mesh edges against the explicit result on both sides, incremental == explicit in every
// face of all-emitter-EV scenes, and the shared store.
#include <gtest/gtest.h>

#include <map>
#include <set>

#include "backprojection/classify.h"
#include "backprojection/explicit.h"
#include "backprojection/face_backprojection.h"
#include "backprojection/incremental.h"
#include "events/wedge.h"
#include "face_bp_support.h"
#include "geometry/irradiance.h"
#include "util/random.h"

namespace penumbra {
namespace {

using testing::mesh_it;

// Evaluating the lists of an explicit instance at the same point reproduces it: positions and
// Eq. 1 (random floor points of builtin:simple, shadowed and lit).
TEST(FaceBackprojection, EvaluationReproducesExplicitInstance) {
  const Scene scene = make_builtin_scene("simple");
  const RayTracer tracer(scene);
  const ExplicitBackprojector ex(scene, tracer);
  const BackprojectionEvaluator ev(scene);
  Pcg32 rng(7, 1);
  BpScratch scratch;
  int shadowed = 0;
  const Bounds3 bb = scene.bounds();
  for (int i = 0; i < 400; ++i) {
    const Vec3 P(bb.lo.x() + rng.uniform() * (bb.hi.x() - bb.lo.x()),
                 bb.lo.y() + rng.uniform() * (bb.hi.y() - bb.lo.y()), bb.lo.z() + 1e-3);
    const Vec3 n = Vec3::UnitZ();
    for (EmitterId k = 0; k < EmitterId(scene.emitters.size()); ++k) {
      const BackprojectionInstance inst = ex.compute(k, P);
      const FaceBackprojection bp = lists_of(inst);
      const BackprojectionInstance back = ev.instance(bp, P);
      EXPECT_EQ(back.signature(), inst.signature());
      const RGB a = irradiance(inst, scene.emitters[k], P, n), b = ev.irradiance(bp, P, n, scratch);
      EXPECT_NEAR(b[0], a[0], 1e-9 * std::max(1.0, std::abs(a[0])));
      for (size_t p = 0; p < inst.polygons.size(); ++p)
        for (const BpVertex& v : inst.polygons[p].outer.vertices)
          EXPECT_LT((ev.position(k, v.element, P) - v.position).norm(), 1e-9);
      shadowed += !inst.empty() && !inst.full(scene.emitters[k]);
    }
  }
  EXPECT_GT(shadowed, 20);
}

TEST(FaceBackprojection, StoreSharesEqualLists) {
  const Scene scene = make_builtin_scene("simple");
  BackprojectionStore store;
  const int a = store.intern(full_lists(0, scene.emitters[0]));
  FaceBackprojection rotated;  // the same loop, starting elsewhere
  rotated.emitter = 0;
  const int m = int(scene.emitters[0].vertices.size());
  std::vector<BpElement> l;
  for (int i = 0; i < m; ++i) l.push_back(BpElement::emitter_vertex((i + 1) % m));
  rotated.add_loop(l);
  EXPECT_EQ(store.intern(rotated), a);
  EXPECT_NE(store.intern(empty_lists(0)), a);
  EXPECT_EQ(store.size(), 2);
}

// Every single-generator edge of the mesh, crossed in both directions from the explicit lists
// of one side, gives the explicit lists of the other. Returns the splices used, by name.
std::map<std::string, int> check_every_crossing(const testing::MeshedScene& m, int* crossings) {
  const SceneAdjacency adj(m.scene);
  const IncrementalUpdater up(m.scene, adj);
  const ExplicitBackprojector ex(m.scene, *m.tracer);
  std::map<std::string, int> rules;
  for (const ReceiverRecord& rec : m.dm.receivers()) {
    const ReceiverMesh& mesh = *rec.mesh;
    testing::for_each_interior_edge(mesh, [&](EdgeHandle e, HalfedgeHandle, FaceHandle fa, FaceHandle fb) {
      const GeneratorList& gens = mesh.generators(e);
      if (gens.size() != 1) return;
      const Vec3 qa = mesh.frame().to_3d(mesh.interior_point(fa)), qb = mesh.frame().to_3d(mesh.interior_point(fb));
      const FaceBackprojection la = lists_of(ex.compute(rec.emitter, qa)), lb = lists_of(ex.compute(rec.emitter, qb));
      for (int dir = 0; dir < 2; ++dir) {
        FaceBackprojection out;
        std::string rule;
        const auto r = dir == 0 ? up.cross(la, gens, qa, qb, out, &rule) : up.cross(lb, gens, qb, qa, out, &rule);
        const FaceBackprojection& want = dir == 0 ? lb : la;
        if (la == lb) continue;  // an edge with no change from this receiver (e.g. seen from its dark side)
        EXPECT_EQ(int(r), int(IncrementalUpdater::Result::Ok))
            << "receiver " << rec.polygon << " edge " << e.i << " " << to_string(gens[0].type) << " from "
            << (dir ? lb : la).text() << " to " << want.text();
        if (r != IncrementalUpdater::Result::Ok) continue;
        EXPECT_EQ(out.text(), want.text()) << "rule " << rule << " receiver " << rec.polygon << " edge " << e.i;
        ++rules[rule];
        ++*crossings;
      }
    });
  }
  return rules;
}

// Fig. 7 and Fig. 8 on a small rotated plate whose shadow passes through every configuration:
// an emitter corner cut off (P1) and restored (P1'), a corner triangle vanishing (P2) and
// appearing (P2'), an edge swinging across a corner (P4, P4'), the plate's corner notching an emitter edge (P5', P5),
// and the projection turning into a hole or back (the splices P3, P3').
TEST(IncrementalRules, EachSpliceAgreesWithExplicitOnBothSides) {
  std::map<std::string, int> all;
  int crossings = 0;
  for (double angle : {0.35, 0.6}) {
    const auto m = mesh_it(testing::rotated_plate_scene(0.2, 1.0, angle));
    for (auto& [k, v] : check_every_crossing(*m, &crossings)) all[k] += v;
  }
  for (const char* r : {"P1 ", "P1' ", "P2 ", "P2' ", "P3 ", "P3' ", "P4 ", "P4' ", "P5 ", "P5' "})
    EXPECT_GT(all[r], 0) << "rule " << r << " never used";
  EXPECT_GT(crossings, 50);
  std::string seen;
  for (auto& [k, v] : all) seen += "[" + k + "] x" + std::to_string(v) + " ";
  std::printf("rules used: %s\n", seen.c_str());
}

TEST(IncrementalRules, CrossingsOfBoxAndTiltedPlateAgree) {
  int crossings = 0;
  for (auto* make : {&testing::tilted_plate_scene, &testing::floating_box_scene}) {
    const auto m = mesh_it(make());
    check_every_crossing(*m, &crossings);
  }
  EXPECT_GT(crossings, 20);
}

// Incremental == explicit in every face.
void expect_incremental_equals_explicit(testing::MeshedScene& m, long* fallbacks) {
  BackprojectionStats si, se;
  const MeshBackprojections inc = compute_backprojections(m.dm, *m.tracer, BpMethod::Incremental, 1, &si);
  std::vector<std::vector<std::string>> texts;
  for (const ReceiverRecord& r : m.dm.receivers()) {
    texts.emplace_back();
    for (int f = 1; f < r.mesh->num_faces(); ++f) texts.back().push_back(inc.of(*r.mesh, FaceHandle(f))->text());
  }
  const MeshBackprojections exp = compute_backprojections(m.dm, *m.tracer, BpMethod::Explicit, 1, &se);
  long faces = 0;
  for (size_t ri = 0; ri < m.dm.receivers().size(); ++ri) {
    const ReceiverRecord& r = m.dm.receivers()[ri];
    for (int f = 1; f < r.mesh->num_faces(); ++f, ++faces)
      EXPECT_EQ(texts[ri][f - 1], exp.of(*r.mesh, FaceHandle(f))->text())
          << m.scene.source << " receiver " << r.polygon << " face " << f;
  }
  EXPECT_EQ(si.faces, faces);
  EXPECT_EQ(se.explicit_faces, faces);
  *fallbacks = si.fallbacks;
}

TEST(IncrementalBackprojection, EqualsExplicitInEveryFace) {
  long fb = 0;
  expect_incremental_equals_explicit(*mesh_it(make_builtin_scene("simple")), &fb);
  EXPECT_EQ(fb, 0) << "builtin:simple";
  expect_incremental_equals_explicit(*mesh_it(testing::tilted_plate_scene()), &fb);
  EXPECT_EQ(fb, 0) << "tilted plate";
  expect_incremental_equals_explicit(*mesh_it(testing::floating_box_scene()), &fb);
  EXPECT_EQ(fb, 0) << "floating box";
  expect_incremental_equals_explicit(*mesh_it(testing::rotated_plate_scene(0.2, 1.0, 0.35)), &fb);
  EXPECT_EQ(fb, 0) << "rotated plate";
}

}  // namespace
}  // namespace penumbra

namespace penumbra {
namespace {

// A box over the floor whose side planes cut the light (faces seen edge-on), triangulated or
// not, and a box resting on the floor (D0 contact lines around its footprint).
Scene box_scene(bool triangulated, double z0) {
  SceneBuilder b = testing::floor_and_square_light(triangulated ? "test:edge-on-box-tri" : "test:edge-on-box");
  const ObjectId o = b.add_object("box", RGB::Constant(0.5), false);
  Vec3 c[8];
  for (int i = 0; i < 8; ++i) {
    const Vec3 p((i & 1) ? 0.7 : 0.3, (i & 2) ? 0.65 : 0.2, (i & 4) ? z0 + 0.4 : z0);
    c[i] = testing::rot_z(p, 0.5, 0.5, 0.3);
  }
  // Faces as quads (outward), or each split into two coplanar triangles.
  const int quads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
  for (const auto& q : quads) {
    if (triangulated) {
      b.add_polygon(o, {c[q[0]], c[q[1]], c[q[2]]}, "");
      b.add_polygon(o, {c[q[0]], c[q[2]], c[q[3]]}, "");
    } else {
      b.add_polygon(o, {c[q[0]], c[q[1]], c[q[2]], c[q[3]]}, "");
    }
  }
  return b.build();
}

// The crossings of the edges whose generators include `type` (face seen edge-on: non-emitter EV
// with a polygon; D0 contact), from the explicit lists of each side whose explicit lists are
// complete: every result the update gives equals the other side's explicit lists. Returns the
// rules used.
std::map<std::string, int> check_crossings_of(const testing::MeshedScene& m, bool face_plane, int* results) {
  const VerifyReport rep = testing::verify_explicit(const_cast<testing::MeshedScene&>(m));
  std::set<std::pair<int, int>> incomplete;
  for (const IncompleteFace& f : rep.incomplete) incomplete.insert({f.polygon, f.face});
  const SceneAdjacency adj(m.scene);
  const IncrementalUpdater up(m.scene, adj, m.tracer.get());
  const ExplicitBackprojector ex(m.scene, *m.tracer);
  std::map<std::string, int> rules;
  for (const ReceiverRecord& rec : m.dm.receivers()) {
    const ReceiverMesh& mesh = *rec.mesh;
    testing::for_each_interior_edge(mesh, [&](EdgeHandle e, HalfedgeHandle, FaceHandle fa, FaceHandle fb) {
      if (incomplete.count({rec.polygon, fa.i}) || incomplete.count({rec.polygon, fb.i})) return;
      bool wanted = false;
      for (const Generator& g : mesh.generators(e))
        wanted |= face_plane ? g.type == SurfaceType::NonEmitterEV && g.ids[2] >= 0 : g.type == SurfaceType::D0Contact;
      if (!wanted) return;
      const Vec3 qa = mesh.frame().to_3d(mesh.interior_point(fa)), qb = mesh.frame().to_3d(mesh.interior_point(fb));
      const FaceBackprojection la = lists_of(ex.compute(rec.emitter, qa)), lb = lists_of(ex.compute(rec.emitter, qb));
      for (int dir = 0; dir < 2; ++dir) {
        FaceBackprojection out;
        std::string rule;
        const auto r = dir == 0 ? up.cross(la, mesh.generators(e), qa, qb, out, &rule)
                                : up.cross(lb, mesh.generators(e), qb, qa, out, &rule);
        if (r != IncrementalUpdater::Result::Ok) continue;
        EXPECT_EQ(out.text(), (dir == 0 ? lb : la).text())
            << m.scene.source << " rule " << rule << " receiver " << rec.polygon << " edge " << e.i << " from "
            << (dir ? lb : la).text();
        ++rules[rule];
        ++*results;
      }
    });
  }
  return rules;
}

TEST(IncrementalRules, FaceSeenEdgeOnAgreesWithExplicitOnBothSides) {
  for (bool tri : {false, true}) {
    const auto m = mesh_it(box_scene(tri, 0.8));
    int results = 0;
    const auto rules = check_crossings_of(*m, true, &results);
    int swaps = 0;
    for (auto& [k, v] : rules) swaps += k.find("F ") != std::string::npos ? v : 0;
    EXPECT_GT(swaps, 4) << m->scene.source;
    std::string seen;
    for (auto& [k, v] : rules) seen += "[" + k + "] x" + std::to_string(v) + " ";
    std::printf("%s: rules used: %s\n", m->scene.source.c_str(), seen.c_str());
  }
}

// Crossing a D0 contact line into the footprint of a closed box resting on the floor: nothing
// is seen there (the explicit lists are empty).
TEST(IncrementalRules, IntoTheFootprintOfARestingBoxIsEmpty) {
  const auto m = mesh_it(box_scene(false, 0.0));
  int results = 0;
  const auto rules = check_crossings_of(*m, false, &results);
  EXPECT_GT(rules.count("D0 ") ? rules.at("D0 ") : 0, 0);
}

// The shadow rays' exact test (segment_clear) near an edge shared by two faces: a V of two
// one-sided quads meeting along a ridge, segments from the floor to the light through one face
// at delta from the ridge, crossing the other face's plane just before it, outside that face.
// Single-precision tracing reports the other face; a walk that went on past the rejected hit
// (its t plus 1e-6 of the segment) skipped the face right behind it: 165 of 188 segments at
// delta 1e-10 (168 at 1e-8) were called clear. Each polygon near the segment is decided in
// double precision: every one is blocked, and a segment passing above the V is clear.
TEST(ShadowRays, SegmentPastARejectedHitStillMeetsTheFaceBehindIt) {
  SceneBuilder b = testing::floor_and_square_light("test:valley");
  const ObjectId o = b.add_object("valley", RGB::Constant(0.5), false);
  b.add_polygon(o, {{-0.5, 0.5, 1}, {1.5, 0.5, 1}, {1.5, 0.1, 1.3}, {-0.5, 0.1, 1.3}}, "a");
  b.add_polygon(o, {{-0.5, 0.5, 1}, {-0.5, 0.9, 1.3}, {1.5, 0.9, 1.3}, {1.5, 0.5, 1}}, "b");
  const Scene scene = b.build();
  const RayTracer tracer(scene);
  const double tol = 1e-9 * scene.bounds().extent();
  for (double delta : {1e-8, 1e-10}) {
    int n = 0, clear = 0;
    for (int k = 0; k < 200; ++k) {
      const double x = 0.05 + 0.0045 * k;
      const Vec3 from(x + 0.1, 0.3 + 0.0007 * k, 0), on_b(x, 0.5 + delta, 1 + 0.75 * delta);
      const Vec3 target = from + ((2 - from.z()) / (on_b - from).z()) * (on_b - from);
      if (!(target.x() > 0 && target.x() < 1 && target.y() > 0 && target.y() < 1)) continue;
      ++n;
      clear += segment_clear(scene, tracer, from, target, tol);
    }
    EXPECT_GT(n, 150);
    EXPECT_EQ(clear, 0) << "delta " << delta << ": " << clear << " of " << n << " segments through b called clear";
  }
  EXPECT_TRUE(segment_clear(scene, tracer, {0.5, -3, 0}, {0.05, 0.05, 2}, tol));
}

}  // namespace
}  // namespace penumbra

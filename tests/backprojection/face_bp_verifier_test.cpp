// The completeness verifier (paper §4.1): 100% complete faces on all-emitter-EV scenes, and it
// fails a planted error (one face's lists corrupted) — the verifier must be able to fail.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>

#include "backprojection/classify.h"
#include "backprojection/verifier.h"
#include "face_bp_support.h"
#include "geometry/irradiance.h"
#include "io/scene_loader.h"
#include "test_paths.h"

namespace penumbra {
namespace {

using testing::mesh_it;

VerifyReport verify(const testing::MeshedScene& m, MeshBackprojections& bps, int k, int grid = 0) {
  VerifyOptions o;
  o.points_per_face = k;
  o.threads = 1;
  o.grid = grid;
  return verify_backprojections(m.dm, bps, *m.tracer, o);
}

TEST(Verifier, AllFacesCompleteOnEmitterEvScenes) {
  for (Scene s : {make_builtin_scene("simple"), testing::tilted_plate_scene(), testing::floating_box_scene()}) {
    const auto m = mesh_it(std::move(s));
    BackprojectionStats st;
    MeshBackprojections bps = compute_backprojections(m->dm, *m->tracer, BpMethod::Incremental, 1, &st);
    const VerifyReport r = verify(*m, bps, 3);
    EXPECT_EQ(r.faces_complete, r.faces_checked) << m->scene.source << ": " << r.to_json().dump();
    EXPECT_LE(r.worst_relative_error, 1e-6) << m->scene.source;
    EXPECT_TRUE(r.pass());
    EXPECT_GT(r.points, 2 * r.faces_checked);
  }
}

TEST(Verifier, FindsAPlantedError) {
  const auto m = mesh_it(make_builtin_scene("simple"));
  BackprojectionStats st;
  MeshBackprojections bps = compute_backprojections(m->dm, *m->tracer, BpMethod::Incremental, 1, &st);
  // Corrupt the lists of one penumbral face: drop its first loop's last element (a vertex of
  // the visible region missing) — a new store entry so only this face is affected.
  const ReceiverRecord* target = nullptr;
  FaceHandle face;
  for (const ReceiverRecord& r : m->dm.receivers())
    for (int f = 1; f < r.mesh->num_faces() && !target; ++f) {
      const FaceBackprojection* b = bps.of(*r.mesh, FaceHandle(f));
      if (r.mesh->face_class(FaceHandle(f)) == FaceClass::Penumbra && b && b->loop_end[0] > 3)
        target = &r, face = FaceHandle(f);
    }
  ASSERT_NE(target, nullptr);
  FaceBackprojection bad = *bps.of(*target->mesh, face);
  bad.elements.erase(bad.elements.begin() + bad.loop_end[0] - 1);
  for (int& e : bad.loop_end) --e;
  target->mesh->set_backprojection(face, bps.store.intern(bad));
  const VerifyReport r = verify(*m, bps, 2);
  EXPECT_FALSE(r.pass());
  ASSERT_EQ(r.incomplete.size(), 1u);
  EXPECT_EQ(r.incomplete[0].face, face.i);
  EXPECT_EQ(r.incomplete[0].polygon, target->polygon);
  EXPECT_GT(r.worst_relative_error, 1e-6);
  // The explicit instance is the same at both points: no event is missing, the lists are wrong.
  EXPECT_STREQ(r.incomplete[0].likely_missing.c_str(), kWrongListsLabel);
}

// Eq. 1 giving NaN (planted: a NaN radiance channel set after the builder's check) must fail
// the verification: NaN compares false with the tolerance, so max() and `>` would drop it.
TEST(Verifier, FailsOnNanIrradiance) {
  const auto m = mesh_it(make_builtin_scene("simple"));
  MeshBackprojections bps = compute_backprojections(m->dm, *m->tracer, BpMethod::Incremental, 1, nullptr);
  ASSERT_TRUE(verify(*m, bps, 2).pass());
  m->scene.emitters[0].radiance[1] = std::numeric_limits<double>::quiet_NaN();
  const VerifyReport r = verify(*m, bps, 2);
  EXPECT_FALSE(r.pass());
  EXPECT_FALSE(r.worst_relative_error <= r.tolerance);
  EXPECT_FALSE(r.inaccurate.empty()) << "complete faces whose Eq. 1 is NaN";
}

// The irradiance check is relative wherever Eq. 1 does not cancel. A plate under the light whose
// plane leaves a strip 1e-3 wide of it above its horizon gets ~3.4e-7 of the light's irradiance
// on a surface parallel to it (E_par): there a planted error of 1e-3 of the lists' irradiance
// must fail, though it is only ~3e-10 of E_par — within the earlier floor (1e-3 of E_par, so an
// absolute 1e-9 E_par at the tolerance 1e-6), which let it pass. The unplanted evaluations at the
// same points agree within the rounding allowance, and the whole scene verifies.
TEST(Verifier, RelativeErrorFailsAtALowIrradianceReceiver) {
  SceneBuilder b = testing::floor_and_square_light("test:strip-above-the-horizon");
  // The plane through P with normal n meets the light's plane (z = 2) along x = w: only the
  // light's strip 0 <= x <= w is above the plate's horizon.
  const double w = 1e-3, theta = std::atan2(1.0, w - 0.5);
  const Vec3 P0(0.5, 0.5, 1.0), n(-std::sin(theta), 0, std::cos(theta));
  const Vec3 e1(0, 1, 0), e2 = n.cross(e1);  // e1 x e2 = n: the loop below is CCW about n
  const double h = 0.05;
  const ObjectId o = b.add_object("plate", RGB::Constant(0.5), false);
  b.add_polygon(o, {P0 - h * e1 - h * e2, P0 + h * e1 - h * e2, P0 + h * e1 + h * e2, P0 - h * e1 + h * e2}, "plate");
  const auto m = mesh_it(b.build());
  MeshBackprojections bps = compute_backprojections(m->dm, *m->tracer, BpMethod::Incremental, 1, nullptr);
  const VerifyReport all = verify(*m, bps, 4);
  EXPECT_TRUE(all.pass()) << all.to_json().dump();

  const Scene& scene = m->scene;
  const Emitter& em = scene.emitters[0];
  const ExplicitBackprojector oracle(scene, *m->tracer);
  const BackprojectionEvaluator eval(scene);
  BpScratch scratch;
  int points = 0;
  for (const ReceiverRecord& rec : m->dm.receivers()) {
    if (scene.objects[scene.polygons[rec.polygon].object].name != "plate") continue;
    ASSERT_NEAR(rec.normal.dot(n), 1.0, 1e-12);
    for (int fi = 1; fi < rec.mesh->num_faces(); ++fi) {
      const FaceBackprojection* bp = bps.of(*rec.mesh, FaceHandle(fi));
      ASSERT_NE(bp, nullptr);
      const Vec3 P = rec.mesh->frame().to_3d(rec.mesh->interior_point(FaceHandle(fi)));
      const BackprojectionInstance want = oracle.compute(0, P);
      double want_scale = 0, got_scale = 0;
      const RGB e_want = irradiance(want, em, P, rec.normal, &want_scale);
      (void)irradiance(eval.instance(*bp, P), em, P, rec.normal, &got_scale);
      const RGB e_got = eval.irradiance(*bp, P, rec.normal, scratch);
      const double floor = kEq1RoundingFloor * em.radiance.maxCoeff() * std::max(want_scale, got_scale);
      const double e_par = irradiance_from_emitter(em, P, -em.normal).mean();
      const double fraction = e_want.mean() / e_par;
      EXPECT_GT(fraction, 1e-7);
      EXPECT_LT(fraction, 1e-6);
      ++points;
      EXPECT_LE(irradiance_error(e_got, e_want, floor), 1e-6);
      const RGB planted = e_got * (1 + 1e-3);
      EXPECT_GT(irradiance_error(planted, e_want, floor), 1e-6) << "fraction of E_par " << fraction;
      // The earlier floor: relative to max(E, 1e-3 E_par).
      const double earlier = (planted - e_want).abs().maxCoeff() / std::max(e_want.mean(), 1e-3 * e_par);
      EXPECT_LE(earlier, 1e-6);
      std::printf("plate face %d: E / E_par %.3g, lists' error %.3g, planted %.3g (earlier floor %.3g)\n", fi, fraction,
                  irradiance_error(e_got, e_want, floor), irradiance_error(planted, e_want, floor), earlier);
    }
  }
  EXPECT_GT(points, 0);
}

// The floor: above it the error is relative to the explicit value, below it relative to the
// floor (an absolute scale); NaN never passes.
TEST(Verifier, IrradianceErrorIsRelativeAboveTheFloor) {
  const RGB want = RGB::Constant(2.0);
  EXPECT_NEAR(irradiance_error(RGB::Constant(2.0 + 2e-6), want, 1e-9), 1e-6, 1e-15);
  EXPECT_NEAR(irradiance_error(RGB(2.0, 2.0 + 3e-6, 2.0), want, 1e-9), 1.5e-6, 1e-15);  // worst channel
  // Tiny E (a sliver above the horizon): the floor decides.
  const RGB tiny = RGB::Constant(1e-16);
  EXPECT_NEAR(irradiance_error(RGB::Constant(1e-16 + 0.5e-15), tiny, 1e-9), 5e-7, 1e-18);
  EXPECT_NEAR(irradiance_error(RGB::Constant(1e-16 + 2e-15), tiny, 1e-9), 2e-6, 1e-18);
  EXPECT_FALSE(irradiance_error(RGB::Constant(std::numeric_limits<double>::quiet_NaN()), want, 1e-9) <= 1.0);
  EXPECT_FALSE(irradiance_error(RGB::Constant(3.0), want, std::numeric_limits<double>::quiet_NaN()) <= 1.0);
}

// A mesh without its non-emitter events (two plates at different heights, D0 and emitter EV only)
// with per-face explicit lists: each incomplete face holds a missing event (the explicit instance
// changes inside it), and the report names an event class, not wrong lists.
TEST(Verifier, MissingEventsAreNotReportedAsWrongLists) {
  SceneBuilder b = testing::floor_and_square_light("test:two-plates");
  auto plate = [&](const std::string& name, double cx, double cy, double h, double z, double a) {
    const ObjectId o = b.add_object(name, RGB::Constant(0.5), false);
    std::vector<Vec3> q = {{cx - h, cy - h, z}, {cx + h, cy - h, z}, {cx + h, cy + h, z}, {cx - h, cy + h, z}};
    for (Vec3& p : q) p = testing::rot_z(p, 0.5, 0.5, a);
    b.add_polygon(o, q, name);
  };
  plate("upper", 0.5, 0.5, 0.17, 1.3, 0.3);
  plate("lower", 0.62, 0.57, 0.13, 0.8, 0.7);
  MeshingOptions mo;
  mo.threads = 1;
  mo.nonemitter_ev = mo.eeee = mo.eee = false;
  const auto m = mesh_it(b.build(), mo);
  MeshBackprojections bps = compute_backprojections(m->dm, *m->tracer, BpMethod::Explicit, 1, nullptr);
  const VerifyReport r = verify(*m, bps, 4);
  ASSERT_FALSE(r.incomplete.empty());
  for (const IncompleteFace& f : r.incomplete) EXPECT_STRNE(f.likely_missing.c_str(), kWrongListsLabel) << f.face;
}

// The grid: every centre of a 40 x 40 grid per receiver inside a bounded face is checked against
// that face's lists. On a complete mesh none is wrong; one face's corrupted lists make exactly the
// grid points inside that face wrong (counted by locating each centre independently here).
TEST(Verifier, GridCountsThePointsOfAWrongFace) {
  const auto m = mesh_it(make_builtin_scene("simple"));
  MeshBackprojections bps = compute_backprojections(m->dm, *m->tracer, BpMethod::Incremental, 1, nullptr);
  const int n = 40;
  const VerifyReport ok = verify(*m, bps, 1, n);
  EXPECT_EQ(ok.grid, n);
  EXPECT_GT(ok.grid_points, long(n) * n);
  EXPECT_EQ(ok.grid_wrong_points, 0);
  EXPECT_TRUE(ok.grid_wrong.empty());
  EXPECT_LE(ok.grid_worst_relative_error, 1e-6);
  EXPECT_TRUE(ok.pass());
  // The penumbral face with the most grid centres inside it gets lists missing one vertex.
  const ReceiverRecord* target = nullptr;
  FaceHandle face;
  long best = 0;
  for (const ReceiverRecord& r : m->dm.receivers()) {
    Box2 box;
    for (const Vec2& q : r.mesh->outline()) box.extend(q);
    std::vector<long> count(size_t(r.mesh->num_faces()), 0);
    for (int iy = 0; iy < n; ++iy)
      for (int ix = 0; ix < n; ++ix) {
        const Vec2 q(box.lo.x() + (ix + 0.5) / n * (box.hi.x() - box.lo.x()),
                     box.lo.y() + (iy + 0.5) / n * (box.hi.y() - box.lo.y()));
        const LocateResult l = r.mesh->locate(q);
        if (l.kind == LocateResult::Kind::Face) ++count[size_t(l.face.i)];
      }
    for (int f = 1; f < r.mesh->num_faces(); ++f) {
      const FaceBackprojection* b = bps.of(*r.mesh, FaceHandle(f));
      if (r.mesh->face_class(FaceHandle(f)) == FaceClass::Penumbra && b && b->loop_end[0] > 3 &&
          count[size_t(f)] > best)
        target = &r, face = FaceHandle(f), best = count[size_t(f)];
    }
  }
  ASSERT_NE(target, nullptr);
  ASSERT_GT(best, 1);
  FaceBackprojection bad = *bps.of(*target->mesh, face);
  bad.elements.erase(bad.elements.begin() + bad.loop_end[0] - 1);
  for (int& e : bad.loop_end) --e;
  target->mesh->set_backprojection(face, bps.store.intern(bad));
  const VerifyReport r = verify(*m, bps, 1, n);
  EXPECT_FALSE(r.pass());
  EXPECT_EQ(r.grid_points, ok.grid_points);
  EXPECT_EQ(r.grid_wrong_points, best);
  ASSERT_EQ(r.grid_wrong.size(), 1u);
  EXPECT_EQ(r.grid_wrong[0].face, face.i);
  EXPECT_EQ(r.grid_wrong[0].polygon, target->polygon);
  EXPECT_EQ(r.grid_wrong[0].points, best);
  EXPECT_EQ(r.grid_wrong[0].wrong_points, best);
  EXPECT_GT(r.grid_worst_relative_error, 1e-6);
  EXPECT_EQ(r.to_json()["grid"]["wrong_points"], best);
}

// `penumbra verify`'s check on the scenes the complete mesh is claimed for (paper §3, §4.1): the
// builtin scenes up to 2desks-2chairs, the Cornell box and every model of
// ../shared/scenes/peer-models (skipped where absent), all events, incremental lists, 4 points per
// face: every face complete and the worst irradiance error within 1e-6 (on the rounding floor).
void expect_verify_passes(Scene scene, const std::string& name) {
  MeshingOptions o;  // the CLI's --events all
  o.threads = 1;
  o.nonemitter_ev = o.eeee = o.eee = true;
  const auto m = mesh_it(std::move(scene), o);
  MeshBackprojections bps = compute_backprojections(m->dm, *m->tracer, BpMethod::Incremental, 1, nullptr);
  const VerifyReport r = verify(*m, bps, 4);
  std::string bad;
  for (size_t i = 0; i < r.incomplete.size() && i < 4; ++i)
    bad += "\n  receiver " + std::to_string(r.incomplete[i].polygon) + " face " + std::to_string(r.incomplete[i].face) +
           ": " + r.incomplete[i].likely_missing;
  EXPECT_EQ(r.faces_complete, r.faces_checked) << name << bad;
  EXPECT_LE(r.worst_relative_error, 1e-6) << name;
  EXPECT_TRUE(r.pass()) << name;
  std::printf("[ report   ] %s: %ld / %ld faces complete, worst relative error %.3g\n", name.c_str(), r.faces_complete,
              r.faces_checked, r.worst_relative_error);
}

class VerifyBuiltin : public ::testing::TestWithParam<std::string> {};

TEST_P(VerifyBuiltin, EveryFaceCompleteAndExact) { expect_verify_passes(make_builtin_scene(GetParam()), GetParam()); }

INSTANTIATE_TEST_SUITE_P(Scenes, VerifyBuiltin,
                         ::testing::Values("simple", "table", "cornell", "desk", "desk-chair", "2desks",
                                           "2desks-2chairs"),
                         testing::SceneParamName());

TEST(Verifier, EveryPeerModelCompleteAndExact) {
  const std::vector<std::string> files = testing::peer_model_files();
  if (files.empty()) GTEST_SKIP() << testing::shared_dir() << "/scenes/peer-models absent";
  for (const std::string& f : files) expect_verify_passes(load_scene(f), std::filesystem::path(f).filename().string());
}

// Regions compared by geometry: the lists of a face on a receiver's plane may name either of two
// of the receiver's edges lying on its horizon line (both planes through P are the receiver's
// plane), and those crossings differ by rounding. Where the tied points swap order (x equal up
// to 4e-16) the region is still the same; a vertex 1e-6 off is not. (builtin:desk, the chair's
// side: E3|e362 against E3|e365.)
TEST(Verifier, SameRegionWhateverCoincidentLineIsNamed) {
  auto inst = [](const std::vector<std::pair<Vec3, BpElement>>& pts) {
    BackprojectionInstance r;
    r.emitter = 0;
    BpPolygon p;
    for (const auto& [x, e] : pts) p.outer.vertices.push_back({x, e});
    r.polygons.push_back(p);
    return r;
  };
  using E = BpElement;
  const double z = 2.79;
  const BackprojectionInstance want =
      inst({{{1.9350000000000001, 2.8, z}, E::emitter_edge_scene_edge(1, 362)},
            {{2.6785769511846391, 2.8, z}, E::emitter_edge_scene_edge(1, 376)},
            {{2.6785769511846391, 2.6261833144454876, z}, E::scene_edge_scene_edge(376, 378)},
            {{2.7736858529819681, 2.3, z}, E::emitter_edge_scene_edge(3, 378)},
            {{1.9350000000000001, 2.3, z}, E::emitter_edge_scene_edge(3, 365)}});
  BackprojectionInstance got = want;
  auto& v = got.polygons[0].outer.vertices;
  v[0].position.x() = 1.9350000000000003;
  v[4].position.x() = 1.9350000000000005;
  v[4].element = E::emitter_edge_scene_edge(3, 362);
  std::rotate(v.begin(), v.begin() + 2, v.end());
  EXPECT_NE(got.signature(), want.signature());
  EXPECT_TRUE(same_visible_region(got, want, 1e-9));
  EXPECT_TRUE(same_visible_region(want, got, 1e-9));
  // A straight vertex on a coincident line dropped, in one of the two only.
  BackprojectionInstance extra = want;
  extra.polygons[0].outer.vertices.insert(extra.polygons[0].outer.vertices.begin() + 1,
                                          {{2.3, 2.8, z}, E::emitter_edge_scene_edge(1, 7)});
  EXPECT_TRUE(same_visible_region(extra, want, 1e-9));
  BackprojectionInstance off = want;
  off.polygons[0].outer.vertices[2].position.y() += 1e-6;
  EXPECT_FALSE(same_visible_region(off, want, 1e-9));
}

}  // namespace
}  // namespace penumbra

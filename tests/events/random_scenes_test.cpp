// Random scenes of rotated boxes and prisms floating at different heights over a floor (so that
// many edges are skew and many pairs are parallel), under one tilted and one level light, 20
// seeds: the discontinuity mesh should be complete (paper §3.2.2, §3.3). The oracle is the
// explicit backprojection at 4 points per face (the verifier), on per-face explicit lists: this
// checks the mesh's events alone, not the incremental update rules of §4.1 (whose gap is not
// closed yet). Every seed is kept as a regression case.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <array>
#include <boost/multiprecision/cpp_bin_float.hpp>
#include <cstdio>
#include <cstdlib>
#include <sstream>

#include "../backprojection/face_bp_support.h"
#include "geometry/irradiance.h"
#include "geometry/predicates.h"
#include "io/scene_loader.h"
#include "util/random.h"

namespace penumbra {
namespace {

// Three solids: boxes (hexahedra) and prisms (a convex 3-, 5- or 6-gon extruded), each rotated
// about a random axis, at heights 0.25 .. 1.6 above the floor, over the lights' footprint, their
// bounding spheres apart (no interpenetration). A level unit-square light at z = 2.4 and a
// light tilted 25 degrees about an oblique axis beside it.
Scene random_solids_scene(uint64_t seed, int solids = 3) {
  Pcg32 rng(seed, 0x5eed);
  auto u = [&](double lo, double hi) { return lo + (hi - lo) * rng.uniform(); };
  SceneBuilder b("test:random-solids-" + std::to_string(seed));
  const ObjectId floor = b.add_object("floor", RGB::Constant(0.8), false);
  b.add_polygon(floor, {{-4, -4, 0}, {5, -4, 0}, {5, 5, 0}, {-4, 5, 0}}, "floor");
  b.add_emitter("level", {{0, 0, 2.4}, {0, 1, 2.4}, {1, 1, 2.4}, {1, 0, 2.4}}, RGB::Constant(10), "level");
  {
    const Eigen::AngleAxisd tilt(25.0 * M_PI / 180.0, Vec3(1, 0.4, 0).normalized());
    const Vec3 c(0.9, 0.2, 2.2);
    std::vector<Vec3> q;
    for (const Vec3& p : {Vec3(-0.3, -0.3, 0), Vec3(-0.3, 0.3, 0), Vec3(0.3, 0.3, 0), Vec3(0.3, -0.3, 0)})
      q.push_back(c + tilt * p);
    b.add_emitter("tilted", q, RGB::Constant(20), "tilted");
  }
  std::vector<std::pair<Vec3, double>> placed;  // bounding spheres
  for (int i = 0; i < solids; ++i) {
    const bool box = rng.uniform() < 0.5;
    std::vector<Vec3> local;  // corners relative to the centre
    int sides = 4;
    if (box) {
      const double hx = u(0.06, 0.2), hy = u(0.06, 0.2), hz = u(0.04, 0.15);
      for (int k = 0; k < 8; ++k) local.push_back(Vec3(k & 1 ? hx : -hx, k & 2 ? hy : -hy, k & 4 ? hz : -hz));
    } else {
      sides = std::array<int, 3>{3, 5, 6}[rng.next() % 3];
      const double r = u(0.08, 0.2), h = u(0.05, 0.2), a0 = u(0, 2 * M_PI);
      for (int k = 0; k < sides; ++k) {
        const double a = a0 + 2 * M_PI * (k + u(-0.2, 0.2)) / sides;
        local.push_back(Vec3(r * std::cos(a), r * std::sin(a), -h));
      }
      for (int k = 0; k < sides; ++k) local.push_back(local[k] + Vec3(0, 0, 2 * h));
    }
    double radius = 0;
    for (const Vec3& p : local) radius = std::max(radius, p.norm());
    const Eigen::AngleAxisd aa(u(0, M_PI), Vec3(u(-1, 1), u(-1, 1), u(-1, 1)).normalized());
    Vec3 centre;
    for (int attempt = 0;; ++attempt) {
      centre = Vec3(u(-0.2, 1.3), u(-0.3, 1.2), u(0.25 + radius, 1.6));
      bool clear = centre.z() + radius < 1.9;
      for (const auto& [c, r] : placed) clear &= (c - centre).norm() > r + radius + 0.02;
      if (clear || attempt > 200) break;
    }
    placed.push_back({centre, radius});
    const ObjectId o = b.add_object((box ? "box-" : "prism-") + std::to_string(i), RGB::Constant(0.5), false);
    std::vector<Vec3> w;
    for (const Vec3& p : local) w.push_back(centre + aa * p);
    if (box) {
      Vec3 c[8];
      for (int k = 0; k < 8; ++k) c[k] = w[k];
      b.add_hexahedron(o, c, "");
    } else {
      // Bottom (outward = -axis), top, sides: the local polygon is CCW about +z.
      std::vector<Vec3> bottom, top;
      for (int k = 0; k < sides; ++k) bottom.push_back(w[sides - 1 - k]), top.push_back(w[sides + k]);
      b.add_polygon(o, bottom, "");
      b.add_polygon(o, top, "");
      for (int k = 0; k < sides; ++k) {
        const int l = (k + 1) % sides;
        b.add_polygon(o, {w[k], w[l], w[sides + l], w[sides + k]}, "");
      }
    }
  }
  return b.build();
}

std::unique_ptr<testing::MeshedScene> mesh_all(Scene scene) {
  MeshingOptions o;  // the CLI's --events all
  o.threads = 1;
  o.nonemitter_ev = o.eeee = o.eee = true;
  return testing::mesh_it(std::move(scene), o);
}

std::string describe(const Scene& scene, const VerifyReport& r, size_t show) {
  std::ostringstream s;
  s << r.faces_complete << " / " << r.faces_checked << " faces complete, worst relative error "
    << r.worst_relative_error;
  for (size_t i = 0; i < r.incomplete.size() && i < show; ++i) {
    const IncompleteFace& f = r.incomplete[i];
    s << "\n  receiver " << f.polygon << " emitter " << f.emitter << " face " << f.face << " at (" << f.point.x()
      << ", " << f.point.y() << ", " << f.point.z() << "): likely missing " << f.likely_missing
      << " (receiver's edges:";
    for (EdgeId e : scene.polygons[f.polygon].edges) s << " e" << e;
    s << ")\n    stored:   " << f.stored << "\n    explicit: " << f.expected;
  }
  return s.str();
}

class RandomSolids : public ::testing::TestWithParam<int> {};

void expect_every_face_complete(Scene scene, const std::string& what) {
  auto m = mesh_all(std::move(scene));
  for (const ReceiverRecord& rec : m->dm.receivers()) ASSERT_TRUE(rec.mesh->validate().empty());
  const VerifyReport r = testing::verify_explicit(*m);
  EXPECT_GT(r.faces_checked, 300);
  EXPECT_LE(r.worst_relative_error, r.tolerance) << what << ": " << describe(m->scene, r, 8);
  EXPECT_TRUE(r.pass()) << what << ": " << describe(m->scene, r, 8);
}

// Every seed complete (since the crossings of the horizon's events inside the chord,
// events/receiver_horizon.h: seeds 1, 3, 15 and 20 lacked those, by name only) and exact.
TEST_P(RandomSolids, EveryFaceComplete) {
  expect_every_face_complete(random_solids_scene(uint64_t(GetParam())), "seed " + std::to_string(GetParam()));
}

// Six solids, seed 21 (of 60 checked): a light island on the floor bounded by an edge of a box
// face whose plane cuts the light and by the projections of two edges, of other boxes far below
// that face, that pierce its plane. Across the plane the island passes from one of the face's
// edges to the other; the face-plane fans through the piercing points (events/nonemitter_ev.h)
// were looked for only within the face's size of the face, so that event was missing (2.5e-4
// error).
TEST(RandomSolidsRegressions, SixSolidsSeed21) {
  expect_every_face_complete(random_solids_scene(21, 6), "six solids, seed 21");
}

// Six solids, seeds 12 and 27 (of 200 checked): every face complete, but the face of a box whose
// plane cuts the level light (seed 12; the tilted one, seed 27) leaves a sliver of the light
// above its horizon, of irradiance 4e-15 (4e-10) where the light's full one is ~4. Eq. 1 in
// double resolves that only to ~1e-17 absolute, so the explicit instance and the face's lists,
// both of the same backprojection, differed by 1.3 % (5e-6) relative, rounding alone; the
// verifier's floor was 1e-3 of the receiver's unoccluded irradiance, itself that small there
// (see GrazingReceiverIrradianceIsRounding).
TEST(RandomSolidsRegressions, SixSolidsSeed12) {
  expect_every_face_complete(random_solids_scene(12, 6), "six solids, seed 12");
}
TEST(RandomSolidsRegressions, SixSolidsSeed27) {
  expect_every_face_complete(random_solids_scene(27, 6), "six solids, seed 27");
}
// Seed 194: the same at a point deep in the penumbra of a receiver whose plane cuts the tilted
// light (E 2e-13 where the receiver's unoccluded E is 2e-7): the explicit instance's double Eq. 1
// is 9.5e-4 off the 50-digit one there (worst error 1.5e-6 on the receiver's own floor).
TEST(RandomSolidsRegressions, SixSolidsSeed194) {
  expect_every_face_complete(random_solids_scene(194, 6), "six solids, seed 194");
}

// Eq. 1 in 50 significant digits (Boost.Multiprecision) over an instance's bp-elements: their
// positions from the scene's doubles and P (the evaluator's planes, face_backprojection.h), the
// horizon clip and the edge sums, all without double rounding; the oracle for which of two
// double evaluations of one backprojection is right.
namespace hp {
using Real = boost::multiprecision::cpp_bin_float_50;
struct V {
  Real x, y, z;
};
V of(const Vec3& v) { return {v.x(), v.y(), v.z()}; }
V operator-(const V& a, const V& b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
V operator+(const V& a, const V& b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
V operator*(const Real& s, const V& a) { return {s * a.x, s * a.y, s * a.z}; }
Real dot(const V& a, const V& b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
V cross(const V& a, const V& b) { return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x}; }

// The plane n.x = d of a scene line seen from P: the plane through P and a scene edge, or a
// plane trace's polygon plane.
void line_plane(const Scene& sc, int line, const V& P, V& n, Real& d) {
  if (line >= 0) {
    const Edge& e = sc.edges[line];
    n = cross(of(sc.vertices[e.v0]) - P, of(sc.vertices[e.v1]) - P);
    d = dot(n, P);
  } else {
    const Polygon& p = sc.polygons[plane_trace_polygon(line)];
    n = of(p.normal), d = p.offset;
  }
}

V position(const Scene& sc, EmitterId k, const BpElement& el, const V& P) {
  const Emitter& em = sc.emitters[k];
  V n1, n2;
  Real d1, d2;
  switch (el.type) {
    case BpElement::Type::EmitterVertex:
      return of(em.vertices[el.a]);
    case BpElement::Type::EmitterEdgeSceneEdge: {
      line_plane(sc, el.b, P, n1, d1);
      const V v0 = of(em.vertices[el.a]), dv = of(em.vertices[size_t(em.next(el.a))]) - v0;
      return v0 + ((d1 - dot(n1, v0)) / dot(n1, dv)) * dv;
    }
    case BpElement::Type::SceneEdgeSceneEdge:
      break;
  }
  line_plane(sc, el.a, P, n1, d1);
  line_plane(sc, el.b, P, n2, d2);
  const V n3 = of(em.normal), c23 = cross(n2, n3), c31 = cross(n3, n1), c12 = cross(n1, n2);
  return (Real(1) / dot(n1, c23)) * (d1 * c23 + d2 * c31 + Real(em.offset) * c12);
}

// F (irradiance / radiance) of the instance at P, receiver normal n, each loop horizon-clipped.
double factor(const Scene& sc, const BackprojectionInstance& inst, const Vec3& Pd, const Vec3& nd) {
  const V P = of(Pd), n = of(nd);
  const Real h = dot(n, P);
  Real F = 0;
  auto add = [&](const BpLoop& loop) {
    std::vector<V> q, c;
    for (const BpVertex& v : loop.vertices) q.push_back(position(sc, inst.emitter, v.element, P));
    for (size_t i = 0; i < q.size(); ++i) {
      const V &a = q[i], &b = q[(i + 1) % q.size()];
      const Real da = dot(n, a) - h, db = dot(n, b) - h;
      if (da >= 0) c.push_back(a);
      if ((da >= 0) != (db >= 0)) c.push_back(a + (da / (da - db)) * (b - a));
    }
    for (size_t i = 0; c.size() >= 3 && i < c.size(); ++i) {
      const V a = c[i] - P, b = c[(i + 1) % c.size()] - P, x = cross(b, a);
      const Real len = sqrt(dot(x, x));
      if (len > 0) F += atan2(len, dot(a, b)) * dot(x, n) / len / 2;
    }
  };
  for (const BpPolygon& p : inst.polygons) {
    add(p.outer);
    for (const BpLoop& hole : p.holes) add(hole);
  }
  return double(F);
}
}  // namespace hp

// Seeds 12, 27 and 194 of six solids: on the receivers whose plane cuts an emitter, the explicit
// instance's Eq. 1 in double (the verifier's oracle) and the face's lists' (the evaluator) are
// both off the 50-digit value by up to ~1 % at the worst points (seed 12: 0.77 % and 0.37 % when
// written; the edge terms cancel to F ~ 4e-16; printed, not asserted, so a better-conditioned
// Eq. 1 does not fail here). In units of the rounding scale (geometry/irradiance.h; the larger of
// the two instances') both are within half of what the verifier's floor allows at the tolerance
// 1e-6, so their difference passes: the floor covers double precision's rounding there. And it is
// no looser than that needs: at the same points a difference of 1e-3 of the explicit value fails
// wherever 1e-3 E exceeds 1e-6 of the floor (all but the slivers themselves).
TEST(RandomSolidsRegressions, GrazingReceiverIrradianceIsRounding) {
  for (const uint64_t seed : {12, 27, 194}) {
    auto m = mesh_all(random_solids_scene(seed, 6));
    const Scene& scene = m->scene;
    const MeshBackprojections bps = compute_backprojections(m->dm, *m->tracer, BpMethod::Explicit, 1, nullptr);
    const ExplicitBackprojector oracle(scene, *m->tracer);
    const BackprojectionEvaluator eval(scene);
    BpScratch scratch;
    double worst_explicit = 0, worst_lists = 0, worst_scaled = 0;
    int points = 0, planted_checked = 0;
    for (const ReceiverRecord& rec : m->dm.receivers()) {
      const Emitter& em = scene.emitters[rec.emitter];
      const Polygon& poly = scene.polygons[rec.polygon];
      int above = 0;
      for (const Vec3& v : em.vertices) above += rec.normal.dot(v) > rec.normal.dot(scene.vertex(poly, 0));
      if (above == 0 || above == int(em.vertices.size())) continue;  // its plane does not cut the emitter
      const ReceiverMesh& rm = *rec.mesh;
      for (int fi = 1; fi < rm.num_faces(); ++fi) {
        const FaceBackprojection* bp = bps.of(rm, FaceHandle(fi));
        ASSERT_NE(bp, nullptr);
        const Vec3 P = rm.frame().to_3d(rm.interior_point(FaceHandle(fi)));
        const BackprojectionInstance want = oracle.compute(rec.emitter, P);
        const double L = em.radiance.mean(), exact = L * hp::factor(scene, want, P, rec.normal);
        if (!(exact > 0)) continue;
        ++points;
        double want_scale = 0, got_scale = 0;
        const double e_explicit = irradiance(want, em, P, rec.normal, &want_scale).mean();
        (void)irradiance(eval.instance(*bp, P), em, P, rec.normal, &got_scale);
        const double e_lists = eval.irradiance(*bp, P, rec.normal, scratch).mean();
        const double scale = L * std::max(want_scale, got_scale);
        worst_explicit = std::max(worst_explicit, std::abs(e_explicit - exact) / exact);
        worst_lists = std::max(worst_lists, std::abs(e_lists - exact) / exact);
        worst_scaled =
            std::max(worst_scaled, std::max(std::abs(e_explicit - exact), std::abs(e_lists - exact)) / scale);
        const double floor = kEq1RoundingFloor * scale;
        if (1e-3 * exact > 2e-6 * floor) {
          ++planted_checked;
          EXPECT_GT(irradiance_error(RGB::Constant(exact * (1 + 1e-3)), RGB::Constant(e_explicit), floor), 1e-6);
        }
      }
    }
    std::printf(
        "seed %d: %d points on grazing receivers: double Eq. 1 off the 50-digit one by %.3g (explicit), %.3g "
        "(lists); worst %.3g of the rounding scale (allowed %g); %d points where 1e-3 must fail\n",
        int(seed), points, worst_explicit, worst_lists, worst_scaled, 1e-6 * kEq1RoundingFloor, planted_checked);
    EXPECT_GT(points, 10) << "seed " << seed;
    EXPECT_LE(worst_scaled, 1e-6 * kEq1RoundingFloor / 2) << "seed " << seed;
  }
}

// A tolerance of 1e-13, below what double Eq. 1 resolves at seed 12's grazing points: the faces
// are all complete and, judged there on Eq. 1's rounding floor (counted), none is listed as
// inaccurate and the run passes (the floor tied to the default tolerance failed these exact lists).
// Complete faces over the tolerance are still listed apart: Verifier.FailsOnNanIrradiance.
TEST(RandomSolidsRegressions, ToleranceBelowTheRoundingPassesExactLists) {
  auto m = mesh_all(random_solids_scene(12, 6));
  const MeshBackprojections bps = compute_backprojections(m->dm, *m->tracer, BpMethod::Explicit, 1, nullptr);
  VerifyOptions vo;
  vo.points_per_face = 4, vo.threads = 1, vo.tolerance = 1e-13;
  const VerifyReport r = verify_backprojections(m->dm, bps, *m->tracer, vo);
  EXPECT_EQ(r.faces_complete, r.faces_checked);
  EXPECT_TRUE(r.inaccurate.empty()) << r.inaccurate.size() << " faces, worst " << r.worst_relative_error;
  EXPECT_TRUE(r.pass());
  EXPECT_GT(r.rounding_floor_points, 0);
}

INSTANTIATE_TEST_SUITE_P(Seeds, RandomSolids, ::testing::Range(1, 21));
// Seeds found incomplete beyond the first 20 (of 200 checked), kept as regression cases. 61: a
// prism edge whose two faces are both seen from two vertices of the tilted light and both hidden
// from the other two (a silhouette only from light points between them) was no shadow edge of
// the EEE searches, so the E_eEE surface of it, a box edge and a light edge was never cast
// (3 faces incomplete, 0.2 % error).
INSTANTIATE_TEST_SUITE_P(Regressions, RandomSolids, ::testing::Values(61));

// A wider sweep, run on demand (the seeds beyond the test's, searched for regression cases):
//   PENUMBRA_RANDOM_SOLIDS=1-200 build/penumbra_tests --gtest_filter='RandomSolidsSweep.*'
//   PENUMBRA_RANDOM_SOLIDS=1-60x6 ...      (six solids per scene)
// One line per seed (faces complete, worst relative error; the scene's warnings, such as
// interpenetrating solids where the placement gave up), then the failing seeds. Skipped when
// the variable is unset, so the suite's time does not grow.
TEST(RandomSolidsSweep, FromEnvironment) {
  const char* spec = std::getenv("PENUMBRA_RANDOM_SOLIDS");
  if (!spec) GTEST_SKIP() << "set PENUMBRA_RANDOM_SOLIDS=FIRST-LAST[xSOLIDS] to run the sweep";
  int first = 0, last = 0, solids = 3;
  const int n = std::sscanf(spec, "%d-%dx%d", &first, &last, &solids);
  ASSERT_TRUE(n >= 2 && first <= last && solids >= 1)
      << "PENUMBRA_RANDOM_SOLIDS: expected FIRST-LAST[xSOLIDS], got '" << spec << "'";
  std::vector<int> failing;
  for (int seed = first; seed <= last; ++seed) {
    auto m = mesh_all(random_solids_scene(uint64_t(seed), solids));
    const VerifyReport r = testing::verify_explicit(*m);
    std::printf("seed %d (%d solids): %ld / %ld complete, worst %.3g\n", seed, solids, r.faces_complete,
                r.faces_checked, r.worst_relative_error);
    for (const std::string& w : m->scene.warnings) std::printf("  warning: %s\n", w.c_str());
    if (!r.pass()) failing.push_back(seed);
  }
  std::string list;
  for (int seed : failing) list += " " + std::to_string(seed);
  EXPECT_TRUE(failing.empty()) << failing.size() << " seeds incomplete:" << list;
}

// Eq. 1's rounding against the verifier's floor, run on demand (how the floor was calibrated):
//   PENUMBRA_EQ1_SURVEY=table,2desks-2chairs,seed12,../shared/scenes/peer-models/cube.obj \
//     build/penumbra_tests --gtest_filter='RandomSolidsSweep.Eq1Rounding*'
// (seedN: random solids, six solids, seed N; else a builtin name or a scene file). At the
// verifier's points (4 per face, incremental lists, all events) it prints the worst of
// |explicit - lists|, |explicit - 50 digits| and |lists - 50 digits| in units of the rounding
// scale (geometry/irradiance.h; the verifier allows 16), each with its point, and the worst
// verifier error. Skipped when the variable is unset.
TEST(RandomSolidsSweep, Eq1RoundingSurvey) {
  const char* spec = std::getenv("PENUMBRA_EQ1_SURVEY");
  if (!spec) GTEST_SKIP() << "set PENUMBRA_EQ1_SURVEY=SCENE[,SCENE...] to run the survey";
  std::stringstream list(spec);
  for (std::string item; std::getline(list, item, ',');) {
    Scene sc = item.rfind("seed", 0) == 0            ? random_solids_scene(uint64_t(std::atoi(item.c_str() + 4)), 6)
               : item.find('.') != std::string::npos ? load_scene(item)
                                                     : make_builtin_scene(item);
    auto m = mesh_all(std::move(sc));
    const Scene& scene = m->scene;
    const MeshBackprojections bps = compute_backprojections(m->dm, *m->tracer, BpMethod::Incremental, 1, nullptr);
    const ExplicitBackprojector oracle(scene, *m->tracer);
    const BackprojectionEvaluator eval(scene);
    BpScratch scratch;
    struct Worst {
      double v = 0;
      std::string at;
    } w[4];
    const char* what[4] = {"|explicit - lists| / scale", "|explicit - 50 digits| / scale",
                           "|lists - 50 digits| / scale", "verifier error"};
    long points = 0;
    for (size_t ri = 0; ri < m->dm.receivers().size(); ++ri) {
      const ReceiverRecord& rec = m->dm.receivers()[ri];
      const Emitter& em = scene.emitters[rec.emitter];
      const ReceiverMesh& rm = *rec.mesh;
      for (int fi = 1; fi < rm.num_faces(); ++fi) {
        const FaceBackprojection* bp = bps.of(rm, FaceHandle(fi));
        if (!bp) continue;
        // The verifier's points: the interior point, then its random ones (verifier.cpp).
        std::vector<Vec2> qs{rm.interior_point(FaceHandle(fi))};
        Box2 box;
        const auto loops = rm.boundary_polylines(FaceHandle(fi), 16);
        for (const auto& pl : loops)
          for (const Vec2& q : pl) box.extend(q);
        Pcg32 rng(1, uint64_t(ri) * 1000003u + uint64_t(fi));
        for (int t = 0; t < 64 * 4 && qs.size() < 4; ++t) {
          const Vec2 q(box.lo.x() + rng.uniform() * (box.hi.x() - box.lo.x()),
                       box.lo.y() + rng.uniform() * (box.hi.y() - box.lo.y()));
          const LocateResult l = rm.locate(q, FaceHandle(fi));
          if (l.kind == LocateResult::Kind::Face && l.face == FaceHandle(fi) &&
              point_in_loops(loops, q) == PolygonSide::Inside)
            qs.push_back(q);
        }
        for (const Vec2& q : qs) {
          const Vec3 P = rm.frame().to_3d(q);
          if (!(em.normal.dot(P) - em.offset > 0)) continue;
          ++points;
          const BackprojectionInstance want = oracle.compute(rec.emitter, P);
          double want_scale = 0, got_scale = 0;
          const double L = em.radiance.mean();
          const double Fx = irradiance(want, em, P, rec.normal, &want_scale).mean() / L;
          (void)irradiance(eval.instance(*bp, P), em, P, rec.normal, &got_scale);
          const double Fl = eval.factor(*bp, P, rec.normal, scratch), Fh = hp::factor(scene, want, P, rec.normal);
          const double scale = std::max(want_scale, got_scale);
          auto ratio = [&](double d) { return scale > 0 ? d / scale : d > 0 ? HUGE_VAL : 0.0; };
          const double v[4] = {
              ratio(std::abs(Fx - Fl)), ratio(std::abs(Fx - Fh)), ratio(std::abs(Fl - Fh)),
              irradiance_error(em.radiance * Fl, em.radiance * Fx, kEq1RoundingFloor * em.radiance.maxCoeff() * scale)};
          char at[300];
          std::snprintf(at, sizeof at, "receiver %d face %d at (%.9g, %.9g, %.9g): F %.6g, 50 digits %.6g, scale %.3g",
                        rec.polygon, fi, P.x(), P.y(), P.z(), Fx, Fh, scale);
          for (int k = 0; k < 4; ++k)
            if (!(v[k] <= w[k].v)) w[k] = {v[k], at};
        }
      }
    }
    std::printf("%s: %ld points\n", item.c_str(), points);
    for (int k = 0; k < 4; ++k) std::printf("  %-31s %.3g  %s\n", what[k], w[k].v, w[k].at.c_str());
    EXPECT_LE(w[3].v, 1e-6) << item;
  }
}

}  // namespace
}  // namespace penumbra

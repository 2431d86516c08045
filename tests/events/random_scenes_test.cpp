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
#include <cstdio>
#include <cstdlib>
#include <sstream>

#include "../backprojection/face_bp_support.h"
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
// One line per seed (faces complete, worst relative error), then the failing seeds. Skipped when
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
    if (!r.pass()) failing.push_back(seed);
  }
  std::string list;
  for (int seed : failing) list += " " + std::to_string(seed);
  EXPECT_TRUE(failing.empty()) << failing.size() << " seeds incomplete:" << list;
}

}  // namespace
}  // namespace penumbra

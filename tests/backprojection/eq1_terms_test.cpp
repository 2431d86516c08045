// Eq. 1 at up to four points at once (backprojection/eq1_terms.h). Oracles: the scalar formula
// with libm's atan2 per edge, Lambert's polygon formula of geometry/irradiance.h over the
// instance's loops at each point (its own horizon clipping), and the points one at a time (a
// point's value must not depend on its lane nor on the points beside it: bit for bit).
#include "backprojection/eq1_terms.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "accel/ray_tracer.h"
#include "backprojection/face_backprojection.h"
#include "events/discontinuity_mesh.h"
#include "geometry/irradiance.h"
#include "geometry/vec.h"
#include "render/mesh_estimator.h"
#include "scene/builtin.h"

namespace penumbra {
namespace {

// Four points' loops of m random vertices (edges from 1e-4 to 1e4 in size) seen from random
// points with random unit normals, by coordinate and lane as eq1_loop_sums takes them.
struct Lanes {
  size_t m = 0;
  std::vector<double> v[3];
  double p[12], n[12], h[4];  // h: n.P, the horizon
  Vec3 vertex(size_t i, int l) const { return {v[0][4 * i + l], v[1][4 * i + l], v[2][4 * i + l]}; }
  Vec3 point(int l) const { return {p[l], p[4 + l], p[8 + l]}; }
  Vec3 normal(int l) const { return {n[l], n[4 + l], n[8 + l]}; }
};

Lanes random_lanes(std::mt19937_64& rng, size_t m) {
  std::uniform_real_distribution<double> u(-1, 1);
  Lanes x;
  x.m = m;
  for (auto& c : x.v) c.resize(4 * m);
  for (int l = 0; l < 4; ++l) {
    const double scale = std::pow(10.0, 4 * u(rng));
    const Vec3 P = scale * Vec3(u(rng), u(rng), u(rng)), n = Vec3(u(rng), u(rng), u(rng)).normalized();
    for (int c = 0; c < 3; ++c) x.p[4 * c + l] = P[c], x.n[4 * c + l] = n[c];
    x.h[l] = n.dot(P);
    for (size_t i = 0; i < m; ++i)
      for (int c = 0; c < 3; ++c) x.v[c][4 * i + l] = scale * u(rng);
  }
  return x;
}

// The terms one by one with std::atan2, and the sum of their magnitudes.
double scalar_sum(const Lanes& x, int l, double* mag) {
  double sum = 0;
  *mag = 0;
  for (size_t i = 0; i < x.m; ++i) {
    const Vec3 a = x.vertex(i, l) - x.point(l), c = x.vertex((i + 1) % x.m, l) - x.point(l);
    const Vec3 cx = c.cross(a);
    if (!(cx.squaredNorm() > 0)) continue;
    const double t = std::atan2(cx.norm(), a.dot(c)) * (cx.dot(x.normal(l)) / cx.norm());
    sum += t, *mag += std::abs(t);
  }
  return sum;
}

TEST(Eq1Terms, LoopSumsMatchTheScalarFormulaWithLibmAtan2) {
  std::mt19937_64 rng(7);
  for (int trial = 0; trial < 2000; ++trial) {
    const Lanes x = random_lanes(rng, size_t(1 + trial % 11));
    double got[4] = {0, 0, 0, 0};
    const unsigned above = eq1_loop_sums(x.v[0].data(), x.v[1].data(), x.v[2].data(), x.m, x.p, x.n, x.h, got);
    for (int l = 0; l < 4; ++l) {
      double mag = 0;
      const double want = scalar_sum(x, l, &mag);
      // 1 ulp per atan2 (both), a few roundings per term: far below the 1e-9 of the exactness claims.
      EXPECT_LE(std::abs(got[l] - want), 1e-15 * mag + 1e-300) << "trial " << trial << " lane " << l;
      // The lanes whose loop lies wholly above the horizon (random: no vertex on it).
      bool whole = true;
      for (size_t i = 0; i < x.m; ++i) whole &= x.normal(l).dot(x.vertex(i, l) - x.point(l)) >= 0;
      EXPECT_EQ(bool(above >> l & 1), whole) << "trial " << trial << " lane " << l;
    }
  }
}

TEST(Eq1Terms, ALaneDoesNotDependOnTheOthers) {
  // Each lane's sum equals the sum with that lane's loop and point copied into all four, and
  // adds to the running sum it is given.
  std::mt19937_64 rng(11);
  for (int trial = 0; trial < 500; ++trial) {
    const Lanes x = random_lanes(rng, size_t(1 + trial % 9));
    double all[4] = {0.25, -1.5, 0, 3};
    const unsigned above = eq1_loop_sums(x.v[0].data(), x.v[1].data(), x.v[2].data(), x.m, x.p, x.n, x.h, all);
    for (int l = 0; l < 4; ++l) {
      Lanes y = x;
      for (int r = 0; r < 4; ++r) {
        for (int c = 0; c < 3; ++c) {
          y.p[4 * c + r] = x.p[4 * c + l], y.n[4 * c + r] = x.n[4 * c + l], y.h[r] = x.h[l];
          for (size_t i = 0; i < x.m; ++i) y.v[c][4 * i + r] = x.v[c][4 * i + l];
        }
      }
      const double start[4] = {0.25, -1.5, 0, 3};
      double one[4] = {start[l], start[l], start[l], start[l]};
      const unsigned above1 = eq1_loop_sums(y.v[0].data(), y.v[1].data(), y.v[2].data(), y.m, y.p, y.n, y.h, one);
      EXPECT_EQ(all[l], one[0]) << "trial " << trial << " lane " << l;
      EXPECT_EQ(above >> l & 1, above1 & 1) << "trial " << trial << " lane " << l;
      EXPECT_EQ(one[0], one[3]) << "trial " << trial;
    }
  }
}

TEST(Eq1Terms, Avx2AndSse2AgreeBitForBit) {
  if (!eq1_avx2_supported()) GTEST_SKIP() << "this CPU has no AVX2 + FMA";
  std::mt19937_64 rng(13);
  for (int trial = 0; trial < 2000; ++trial) {
    const Lanes x = random_lanes(rng, size_t(1 + trial % 13));
    double a[4] = {0, 0, 0, 0}, b[4] = {0, 0, 0, 0};
    const unsigned ma = eq1_loop_sums_avx2(x.v[0].data(), x.v[1].data(), x.v[2].data(), x.m, x.p, x.n, x.h, a);
    const unsigned mb = eq1_loop_sums_sse2(x.v[0].data(), x.v[1].data(), x.v[2].data(), x.m, x.p, x.n, x.h, b);
    EXPECT_EQ(ma, mb) << "trial " << trial;
    for (int l = 0; l < 4; ++l) EXPECT_EQ(a[l], b[l]) << "trial " << trial << " lane " << l;
  }
}

TEST(Eq1Terms, AnEdgeThroughThePointAddsNothing) {
  // Vertices 0 and 1 collinear with P (|x| = 0) in every lane: the triangle's other two edges.
  Lanes x;
  x.m = 3;
  for (auto& c : x.v) c.assign(12, 0.0);
  const Vec3 tri[3] = {{1, 0, 1}, {2, 0, 2}, {0, 1, 1}};
  for (int l = 0; l < 4; ++l) {
    for (int c = 0; c < 3; ++c) {
      x.p[4 * c + l] = 0, x.n[4 * c + l] = c == 2 ? 1 : 0, x.h[l] = 0;
      for (size_t i = 0; i < 3; ++i) x.v[c][4 * i + l] = tri[i][c];
    }
  }
  double got[4] = {0, 0, 0, 0};
  EXPECT_EQ(eq1_loop_sums(x.v[0].data(), x.v[1].data(), x.v[2].data(), 3, x.p, x.n, x.h, got), 15u);
  double mag = 0;
  const double want = scalar_sum(x, 0, &mag);
  EXPECT_TRUE(std::isfinite(got[0]));
  EXPECT_NEAR(got[0], want, 1e-15 * mag);
}

// Every face's backprojection of the table scene at random points of its receiver's plane
// (above and below the light's horizon, so loops are clipped in some lanes and not others):
// eq1_factors at four points equals each point alone bit for bit, and equals Lambert's formula
// (geometry/irradiance.h, its own clipping) summed over the instance's signed loops.
TEST(Eq1Factors, FourPointsEqualOneAtATimeAndLambertsFormula) {
  const Scene scene = make_builtin_scene("table");
  const RayTracer tracer(scene);
  MeshForRendering mesh;
  mesh.compute(scene, tracer, BpMethod::Incremental, 2);
  const DiscontinuityMesh& dm = mesh.dm;
  const MeshBackprojections& bps = mesh.bps;
  const BackprojectionEvaluator eval(scene);
  BpScratch s;
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(-1, 1);
  long checked = 0, clipped = 0;
  for (const ReceiverRecord& rec : dm.receivers()) {
    const ReceiverMesh& m = *rec.mesh;
    for (int f = 1; f < m.num_faces(); ++f) {
      const FaceBackprojection* bp = bps.of(m, FaceHandle(f));
      if (!bp || bp->empty()) continue;
      // Four points about the face's first vertex, normals tilted so that some see part of
      // the light below their horizon.
      const Vec3 c = m.frame().to_3d(m.boundary_polylines(FaceHandle(f), 1)[0][0]);
      Vec3 P[4], n[4];
      for (int j = 0; j < 4; ++j) {
        P[j] = c + 1e-2 * Vec3(u(rng), u(rng), u(rng));
        n[j] = (rec.normal + 0.8 * Vec3(u(rng), u(rng), u(rng))).normalized();
      }
      double F4[4], F1[4];
      eq1_factors(eval, *bp, P, n, 4, F4, s);
      for (int j = 0; j < 4; ++j) {
        eq1_factors(eval, *bp, &P[j], &n[j], 1, &F1[j], s);
        EXPECT_EQ(F4[j], F1[j]) << "receiver " << rec.polygon << " face " << f << " point " << j;
        EXPECT_EQ(eval.factor(*bp, P[j], n[j], s), F1[j]);
        // The oracle: the instance's loops at P, each a signed polygon.
        const Emitter& em = scene.emitters[bp->emitter];
        if (!(em.normal.dot(P[j]) - em.offset > 0)) {
          EXPECT_EQ(F1[j], 0.0);
          continue;
        }
        eval.positions(*bp, P[j], s);
        double want = 0, mag = 0;
        bool below = false;
        for (int k = 0; k < bp->loops(); ++k) {
          std::vector<Vec3> loop(s.pos.begin() + bp->loop_begin(k), s.pos.begin() + bp->loop_end[k]);
          for (const Vec3& q : loop) below |= n[j].dot(q - P[j]) < 0;
          const double fk = polygon_irradiance_factor(loop, P[j], n[j]);
          want += fk, mag += std::abs(fk);
        }
        clipped += below;
        EXPECT_NEAR(F1[j], want, 1e-12 * std::max(mag, 1e-3)) << "receiver " << rec.polygon << " face " << f;
        ++checked;
      }
    }
  }
  EXPECT_GT(checked, 200);
  EXPECT_GT(clipped, 20);
}

}  // namespace
}  // namespace penumbra

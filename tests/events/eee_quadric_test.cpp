// The EEE ruled quadric (§3.3.2, Eq. 2 and 3) against independent constructions: rulings built
// here from the lines alone (not through the class), a classical hyperboloid, brute force over
// sampled rulings for the valid region and for the emitter test.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "events/eee_quadric.h"

namespace penumbra {
namespace {

Vec3 random_point(std::mt19937_64& rng, double half) {
  std::uniform_real_distribution<double> u(-half, half);
  return Vec3(u(rng), u(rng), u(rng));
}

// The line through q meeting the lines of e2 and e3, built directly: its point on L2 solves
// det[x2 - q, p3 - q, d3] = 0 (coplanar with L3), linear in the parameter on L2; its point on L3
// is where the plane (q, L2) meets L3. Returns (s, r) or nothing when a line is parallel.
std::optional<std::pair<double, double>> transversal_through(const Vec3& q, const Segment3& e2, const Segment3& e3) {
  const Vec3 d2 = e2.b - e2.a, d3 = e3.b - e3.a;
  const Vec3 n = (e3.a - q).cross(d3);  // normal of the plane (q, L3)
  const double den_s = n.dot(d2);
  const Vec3 m = (e2.a - q).cross(d2);  // normal of the plane (q, L2)
  const double den_r = m.dot(d3);
  if (std::abs(den_s) < 1e-12 * n.norm() * d2.norm() || std::abs(den_r) < 1e-12 * m.norm() * d3.norm())
    return std::nullopt;
  return std::make_pair(n.dot(q - e2.a) / den_s, m.dot(q - e3.a) / den_r);
}

struct Triple {
  Segment3 e1, e2, e3;
};

Triple random_triple(std::mt19937_64& rng) {
  return {{random_point(rng, 1), random_point(rng, 1)},
          {random_point(rng, 1), random_point(rng, 1)},
          {random_point(rng, 1), random_point(rng, 1)}};
}

TEST(EeeQuadric, PointsOnRulingsSatisfyEquation2) {
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> ut(-0.5, 1.5), ul(-2.0, 2.0);
  int checked = 0;
  for (int trial = 0; trial < 200; ++trial) {
    const Triple tr = random_triple(rng);
    const auto q = EeeQuadric::of(tr.e1, tr.e2, tr.e3);
    if (!q) continue;
    const auto c = q->coefficients();
    for (int k = 0; k < 20; ++k) {
      const double t = ut(rng);
      const Vec3 on1 = tr.e1.a + t * (tr.e1.b - tr.e1.a);
      const auto sr = transversal_through(on1, tr.e2, tr.e3);
      if (!sr) continue;
      const Vec3 on3 = tr.e3.a + sr->second * (tr.e3.b - tr.e3.a);
      const Vec3 x = on1 + ul(rng) * (on3 - on1);
      EXPECT_LE(std::abs(q->eval(x)), 1e-9 * q->magnitude(x)) << "trial " << trial;
      // The world coefficients of Eq. 2 give the same zero (relative to the sum of their terms).
      const double terms[10] = {
          c[0] * x.x() * x.x(), c[1] * x.y() * x.y(), c[2] * x.z() * x.z(), c[3] * x.y() * x.z(), c[4] * x.x() * x.z(),
          c[5] * x.x() * x.y(), c[6] * x.x(),         c[7] * x.y(),         c[8] * x.z(),         c[9]};
      double sum = 0, abs_sum = 0;
      for (double v : terms) sum += v, abs_sum += std::abs(v);
      EXPECT_LE(std::abs(sum), 1e-9 * abs_sum);
      ++checked;
    }
    // Off the surface the equation is not zero: points pushed off a ruling along the normal.
    const Vec3 on1 = tr.e1.a + 0.3 * (tr.e1.b - tr.e1.a);
    const Vec3 off = on1 + 0.1 * (tr.e1.b - tr.e1.a).cross(tr.e2.b - tr.e2.a).normalized();
    EXPECT_GT(std::abs(q->eval(off)), 1e-6 * q->magnitude(off));
  }
  EXPECT_GT(checked, 2000);
}

TEST(EeeQuadric, ThreeRulingsOfAHyperboloidGiveThatHyperboloid) {
  // x^2 + y^2 - z^2 = 1 holds the lines (cos a - s sin a, sin a + s cos a, s).
  auto line = [](double a) {
    const Vec3 p(std::cos(a), std::sin(a), 0), d(-std::sin(a), std::cos(a), 1);
    return Segment3{p - d, p + d};
  };
  const auto q = EeeQuadric::of(line(0.0), line(2.1), line(4.2));
  ASSERT_TRUE(q);
  const auto c = q->coefficients();
  const double s = c[0];
  ASSERT_NE(s, 0.0);
  const double expect[10] = {1, 1, -1, 0, 0, 0, 0, 0, 0, -1};
  for (int i = 0; i < 10; ++i) EXPECT_NEAR(c[i] / s, expect[i], 1e-12) << i;
}

TEST(EeeQuadric, FirstEdgeParameterMatchesTheConstruction) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> ut(-0.5, 1.5), ul(-2.0, 2.0);
  int checked = 0;
  for (int trial = 0; trial < 200; ++trial) {
    const Triple tr = random_triple(rng);
    const auto q = EeeQuadric::of(tr.e1, tr.e2, tr.e3);
    if (!q) continue;
    for (int k = 0; k < 10; ++k) {
      const double t = ut(rng);
      const Vec3 on1 = tr.e1.a + t * (tr.e1.b - tr.e1.a);
      const auto sr = transversal_through(on1, tr.e2, tr.e3);
      if (!sr) continue;
      const Vec3 on2 = tr.e2.a + sr->first * (tr.e2.b - tr.e2.a);
      const Vec3 on3 = tr.e3.a + sr->second * (tr.e3.b - tr.e3.a);
      // A point of the ruling, its points on e2 and on e3 (one plane only), and on e1 itself.
      for (const Vec3& x : {Vec3(on1 + ul(rng) * (on3 - on1)), on2, on3, on1}) {
        const auto got = q->first_edge_parameter(x);
        ASSERT_TRUE(got);
        EXPECT_NEAR(*got, t, 1e-7 * (1 + std::abs(t)));
      }
      const auto r = q->ruling(t);
      ASSERT_TRUE(r);
      EXPECT_NEAR(r->s, sr->first, 1e-7 * (1 + std::abs(sr->first)));
      EXPECT_NEAR(r->r, sr->second, 1e-7 * (1 + std::abs(sr->second)));
      ++checked;
    }
  }
  EXPECT_GT(checked, 1000);
}

TEST(EeeQuadric, ValidRegionAgreesWithBruteForceOverRulings) {
  std::mt19937_64 rng(13);
  int with_valid = 0, without = 0;
  for (int trial = 0; trial < 300; ++trial) {
    const Triple tr = random_triple(rng);
    const auto q = EeeQuadric::of(tr.e1, tr.e2, tr.e3);
    if (!q) continue;
    const int n = 2000;
    int valid_samples = 0;
    for (int i = 0; i < n; ++i) {
      const double t = (i + 0.5) / n;
      const Vec3 on1 = tr.e1.a + t * (tr.e1.b - tr.e1.a);
      const auto sr = transversal_through(on1, tr.e2, tr.e3);
      const bool brute = sr && sr->first > 0 && sr->first < 1 && sr->second > 0 && sr->second < 1;
      // Samples within a hair of an interval end may go either way.
      bool near_end = false;
      for (const ParamInterval& v : q->valid()) near_end |= std::abs(t - v.lo) < 1e-6 || std::abs(t - v.hi) < 1e-6;
      if (!near_end) { EXPECT_EQ(q->is_valid(t), brute) << "trial " << trial << " t " << t; }
      valid_samples += brute;
    }
    (valid_samples ? with_valid : without)++;
    for (const ParamInterval& v : q->valid()) {
      EXPECT_LE(0.0, v.lo);
      EXPECT_LT(v.lo, v.hi);
      EXPECT_LE(v.hi, 1.0);
    }
  }
  // Random triples give both kinds, so both branches of the comparison are exercised.
  EXPECT_GT(with_valid, 20);
  EXPECT_GT(without, 20);
}

TEST(EeeQuadric, TraceOnAPlaneHoldsTheRulingsPoints) {
  std::mt19937_64 rng(17);
  std::uniform_real_distribution<double> ut(-0.5, 1.5);
  int checked = 0;
  for (int trial = 0; trial < 100; ++trial) {
    const Triple tr = random_triple(rng);
    const auto q = EeeQuadric::of(tr.e1, tr.e2, tr.e3);
    if (!q) continue;
    ReceiverFrame f;
    f.normal = random_point(rng, 1).normalized();
    f.u = f.normal.unitOrthogonal();
    f.v = f.normal.cross(f.u);
    f.origin = random_point(rng, 1);
    const Conic conic = q->trace(f);
    for (int k = 0; k < 10; ++k) {
      const double t = ut(rng);
      const auto p = q->ruling_on_plane(t, f);
      if (!p || p->norm() > 100) continue;
      // The point lies on the plane's conic (distance estimate |q| / |grad q|)...
      const double g = conic.grad(*p).norm();
      if (g < 1e-6) continue;
      EXPECT_LE(std::abs(conic.eval(*p)) / g, 1e-8 * (1 + p->norm()));
      // ...and on the quadric, with the same first-edge parameter.
      const auto back = q->first_edge_parameter(f.to_3d(*p));
      ASSERT_TRUE(back);
      EXPECT_NEAR(*back, t, 1e-6 * (1 + std::abs(t)));
      ++checked;
    }
  }
  EXPECT_GT(checked, 500);
}

TEST(EeeQuadric, ValidPartMeetsEmitterAgreesWithDenseRulings) {
  std::mt19937_64 rng(19);
  std::uniform_real_distribution<double> uc(-1.0, 1.0), uw(0.05, 0.8);
  int yes = 0, no = 0, disagreements = 0;
  for (int trial = 0; trial < 400; ++trial) {
    const Triple tr = random_triple(rng);
    const auto q = EeeQuadric::of(tr.e1, tr.e2, tr.e3);
    if (!q) continue;
    // An emitter square in the plane z = 1.5 (above the unit box of the edges).
    ReceiverFrame f;
    f.origin = Vec3(0, 0, 1.5);
    const Vec2 c(uc(rng), uc(rng));
    const double w = uw(rng);
    const std::vector<Vec2> square{c + Vec2(-w, -w), c + Vec2(w, -w), c + Vec2(w, w), c + Vec2(-w, w)};
    bool brute = false;
    for (const ParamInterval& v : q->valid())
      for (int i = 0; i <= 20000 && !brute; ++i) {
        const auto p = q->ruling_on_plane(v.lo + (v.hi - v.lo) * (i + 0.5) / 20001.0, f);
        brute = p && (*p - c).cwiseAbs().maxCoeff() < w;
      }
    const bool got = q->valid_part_meets(f, square);
    // Dense sampling can miss only a sliver; it never sees a hit that is not there.
    if (brute) { EXPECT_TRUE(got) << "trial " << trial; }
    disagreements += got != brute;
    (got ? yes : no)++;
  }
  EXPECT_LE(disagreements, 2);
  EXPECT_GT(yes, 20);
  EXPECT_GT(no, 20);
}

TEST(EeeQuadric, DegenerateTriplesHaveNoQuadric) {
  const Segment3 a{{0, 0, 0}, {1, 0, 0}}, b{{0, 1, 1}, {0, 2, 1}}, c{{1, 1, 2}, {1, 1, 3}};
  EXPECT_TRUE(EeeQuadric::of(a, b, c));
  EXPECT_FALSE(EeeQuadric::of(a, {{0, 1, 0}, {2, 1, 0}}, c));       // parallel to a
  EXPECT_FALSE(EeeQuadric::of(a, {{0.5, -1, 0}, {0.5, 1, 0}}, c));  // meets a
}

TEST(EeeQuadric, InvariantUnderTranslationAndScale) {
  std::mt19937_64 rng(23);
  for (int trial = 0; trial < 50; ++trial) {
    const Triple tr = random_triple(rng);
    const auto q = EeeQuadric::of(tr.e1, tr.e2, tr.e3);
    if (!q) continue;
    for (const auto& [shift, scale] :
         {std::pair{Vec3(1e6, -2e6, 5e5), 1.0}, std::pair{Vec3(0, 0, 0), 1e-5}, std::pair{Vec3(3e3, 0, 0), 1e4}}) {
      auto map = [&](const Segment3& s) { return Segment3{s.a * scale + shift, s.b * scale + shift}; };
      const auto m = EeeQuadric::of(map(tr.e1), map(tr.e2), map(tr.e3));
      ASSERT_TRUE(m);
      ASSERT_EQ(m->valid().size(), q->valid().size()) << "trial " << trial;
      for (size_t i = 0; i < q->valid().size(); ++i) {
        EXPECT_NEAR(m->valid()[i].lo, q->valid()[i].lo, 1e-8);
        EXPECT_NEAR(m->valid()[i].hi, q->valid()[i].hi, 1e-8);
      }
    }
  }
}

}  // namespace
}  // namespace penumbra

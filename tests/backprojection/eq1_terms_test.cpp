// Eq. 1's vectorised edge sum (backprojection/eq1_terms.h) against the scalar formula with libm's
// atan2, and its two implementations against each other.
#include "backprojection/eq1_terms.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "geometry/vec.h"

namespace penumbra {
namespace {

struct Edges {
  std::vector<double> x2, xn, ac, scalar;  // scalar: each term by std::atan2 and std::sqrt
};

// m random edges seen from random points, with the receiver normal n: the inputs of the sum.
Edges random_edges(std::mt19937_64& rng, size_t m) {
  std::uniform_real_distribution<double> u(-1, 1);
  Edges e;
  const Vec3 n = Vec3(u(rng), u(rng), u(rng)).normalized();
  while (e.x2.size() < m) {
    const double scale = std::pow(10.0, 4 * u(rng));  // edges from 1e-4 to 1e4 in size
    const Vec3 a = scale * Vec3(u(rng), u(rng), u(rng)), b = scale * Vec3(u(rng), u(rng), u(rng));
    const Vec3 x = b.cross(a);
    if (!(x.squaredNorm() > 0)) continue;
    e.x2.push_back(x.squaredNorm()), e.xn.push_back(x.dot(n)), e.ac.push_back(a.dot(b));
    e.scalar.push_back(std::atan2(x.norm(), a.dot(b)) * (x.dot(n) / x.norm()));
  }
  return e;
}

TEST(Eq1Terms, MatchesTheScalarFormulaWithLibmAtan2) {
  std::mt19937_64 rng(7);
  for (int trial = 0; trial < 2000; ++trial) {
    const Edges e = random_edges(rng, size_t(trial % 11));
    double want = 0, mag = 0;
    for (double t : e.scalar) want += t, mag += std::abs(t);
    const double got = eq1_edge_sum(e.x2.data(), e.xn.data(), e.ac.data(), e.x2.size());
    // 1 ulp per atan2 (both), a few roundings per term: far below the 1e-9 of the exactness claims.
    EXPECT_LE(std::abs(got - want), 1e-15 * mag + 1e-300) << "trial " << trial;
  }
}

TEST(Eq1Terms, ATermDoesNotDependOnItsPlaceInTheList) {
  // The sum of a list equals the in-order sum of the one-edge sums: every lane computes the same.
  std::mt19937_64 rng(11);
  for (int trial = 0; trial < 500; ++trial) {
    const Edges e = random_edges(rng, size_t(1 + trial % 9));
    double one_by_one = 0;
    for (size_t i = 0; i < e.x2.size(); ++i) one_by_one += eq1_edge_sum(&e.x2[i], &e.xn[i], &e.ac[i], 1);
    EXPECT_EQ(eq1_edge_sum(e.x2.data(), e.xn.data(), e.ac.data(), e.x2.size()), one_by_one) << "trial " << trial;
  }
}

TEST(Eq1Terms, Avx2AndSse2AgreeBitForBit) {
  if (!eq1_avx2_supported()) GTEST_SKIP() << "this CPU has no AVX2 + FMA";
  std::mt19937_64 rng(13);
  for (int trial = 0; trial < 2000; ++trial) {
    const Edges e = random_edges(rng, size_t(trial % 13));
    EXPECT_EQ(eq1_edge_sum_avx2(e.x2.data(), e.xn.data(), e.ac.data(), e.x2.size()),
              eq1_edge_sum_sse2(e.x2.data(), e.xn.data(), e.ac.data(), e.x2.size()))
        << "trial " << trial;
  }
}

TEST(Eq1Terms, EmptyListSumsToZero) { EXPECT_EQ(eq1_edge_sum(nullptr, nullptr, nullptr, 0), 0.0); }

}  // namespace
}  // namespace penumbra

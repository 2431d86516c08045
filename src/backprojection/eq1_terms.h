// The edge sum of Lambert's polygon formula (paper Eq. 1; geometry/irradiance.h), the innermost
// loop of the mesh method's shading: per edge (a, b) of a loop seen from P, with x = b x a,
//
//     term = atan2(|x|, a.b) * (x.n / |x|),
//
// from the precomputed |x|^2, x.n and a.b (|x|^2 > 0). The square roots, divisions and atan2s
// are taken several edges at a time: SSE2 or AVX2 square root and division (correctly rounded,
// as the scalar ones) and SLEEF's vector atan2 (within 1 ulp, as libm's). Every edge goes
// through the same functions whatever its place in the list (missing lanes are dummies) and
// the terms are summed in edge order, so the sum depends only on the edges.
#pragma once
#include <cstddef>

namespace penumbra {

// Sum over i < m of the terms, in order; AVX2 where the CPU has AVX2 and FMA, else SSE2.
double eq1_edge_sum(const double* x2, const double* xn, const double* ac, size_t m);

// The two implementations (exposed for the tests). The AVX2 one may only be called where
// eq1_avx2_supported().
double eq1_edge_sum_sse2(const double* x2, const double* xn, const double* ac, size_t m);
double eq1_edge_sum_avx2(const double* x2, const double* xn, const double* ac, size_t m);
bool eq1_avx2_supported();

}  // namespace penumbra

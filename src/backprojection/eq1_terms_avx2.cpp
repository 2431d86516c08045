// Compiled with -mavx2 -mfma -ffp-contract=off (CMakeLists.txt): called only where the CPU has
// both (eq1_avx2_supported); no contraction, so every operation rounds as in the SSE2 path.
#include <immintrin.h>
#include <sleef.h>

#include "backprojection/eq1_terms.h"

namespace penumbra {

double eq1_edge_sum_avx2(const double* x2, const double* xn, const double* ac, size_t m) {
  double sum = 0.0;
  for (size_t i = 0; i < m; i += 4) {
    const size_t k = m - i < 4 ? m - i : 4;  // edges in this group, the other lanes dummies
    alignas(32) double a[4] = {1.0, 1.0, 1.0, 1.0}, b[4] = {1.0, 1.0, 1.0, 1.0}, c[4] = {1.0, 1.0, 1.0, 1.0};
    for (size_t j = 0; j < k; ++j) a[j] = x2[i + j], b[j] = ac[i + j], c[j] = xn[i + j];
    const __m256d len = _mm256_sqrt_pd(_mm256_load_pd(a));
    const __m256d gamma = Sleef_atan2d4_u10(len, _mm256_load_pd(b));
    const __m256d cosd = _mm256_div_pd(_mm256_load_pd(c), len);
    alignas(32) double t[4];
    _mm256_store_pd(t, _mm256_mul_pd(gamma, cosd));
    for (size_t j = 0; j < k; ++j) sum += t[j];
  }
  return sum;
}

}  // namespace penumbra

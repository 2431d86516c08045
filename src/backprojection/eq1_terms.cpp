#include "backprojection/eq1_terms.h"

#include <emmintrin.h>
#include <sleef.h>

namespace penumbra {

double eq1_edge_sum_sse2(const double* x2, const double* xn, const double* ac, size_t m) {
  double sum = 0.0;
  for (size_t i = 0; i < m; i += 2) {
    const bool pair = i + 1 < m;
    const __m128d len = _mm_sqrt_pd(_mm_set_pd(pair ? x2[i + 1] : 1.0, x2[i]));
    const __m128d gamma = Sleef_atan2d2_u10(len, _mm_set_pd(pair ? ac[i + 1] : 1.0, ac[i]));
    const __m128d cosd = _mm_div_pd(_mm_set_pd(pair ? xn[i + 1] : 1.0, xn[i]), len);
    alignas(16) double t[2];
    _mm_store_pd(t, _mm_mul_pd(gamma, cosd));
    sum += t[0];
    if (pair) sum += t[1];
  }
  return sum;
}

bool eq1_avx2_supported() {
  // The CPU does not change while the process runs: asked once.
  static const bool supported = __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
  return supported;
}

double eq1_edge_sum(const double* x2, const double* xn, const double* ac, size_t m) {
  return eq1_avx2_supported() ? eq1_edge_sum_avx2(x2, xn, ac, m) : eq1_edge_sum_sse2(x2, xn, ac, m);
}

}  // namespace penumbra

// Compiled with -mavx2 -mfma -ffp-contract=off (CMakeLists.txt): called only where the CPU has
// both (eq1_avx2_supported); no contraction, so every operation rounds as in the SSE2 path.
#include <immintrin.h>
#include <sleef.h>

#include "backprojection/eq1_terms.h"

namespace penumbra {

unsigned eq1_loop_sums_avx2(const double* vx, const double* vy, const double* vz, size_t m, const double* p,
                            const double* n, const double* h, double* sum) {
  const __m256d px = _mm256_loadu_pd(p), py = _mm256_loadu_pd(p + 4), pz = _mm256_loadu_pd(p + 8);
  const __m256d nx = _mm256_loadu_pd(n), ny = _mm256_loadu_pd(n + 4), nz = _mm256_loadu_pd(n + 8);
  const __m256d zero = _mm256_setzero_pd(), one = _mm256_set1_pd(1.0);
  const __m256d hh = _mm256_loadu_pd(h);
  __m256d s = _mm256_loadu_pd(sum), above = _mm256_castsi256_pd(_mm256_set1_epi64x(-1));
  const __m256d a0x = _mm256_sub_pd(_mm256_loadu_pd(vx), px), a0y = _mm256_sub_pd(_mm256_loadu_pd(vy), py),
                a0z = _mm256_sub_pd(_mm256_loadu_pd(vz), pz);
  __m256d ax = a0x, ay = a0y, az = a0z;
  for (size_t i = 0; i < m; ++i) {
    // Vertex i on the receiving side of the horizon: n.v - h >= 0.
    const __m256d vi = _mm256_add_pd(
        _mm256_add_pd(_mm256_mul_pd(nx, _mm256_loadu_pd(vx + 4 * i)), _mm256_mul_pd(ny, _mm256_loadu_pd(vy + 4 * i))),
        _mm256_mul_pd(nz, _mm256_loadu_pd(vz + 4 * i)));
    above = _mm256_and_pd(above, _mm256_cmp_pd(_mm256_sub_pd(vi, hh), zero, _CMP_GE_OQ));
    __m256d cx = a0x, cy = a0y, cz = a0z;
    if (i + 1 < m) {
      cx = _mm256_sub_pd(_mm256_loadu_pd(vx + 4 * (i + 1)), px);
      cy = _mm256_sub_pd(_mm256_loadu_pd(vy + 4 * (i + 1)), py);
      cz = _mm256_sub_pd(_mm256_loadu_pd(vz + 4 * (i + 1)), pz);
    }
    // x = c x a
    const __m256d xx = _mm256_sub_pd(_mm256_mul_pd(cy, az), _mm256_mul_pd(cz, ay));
    const __m256d xy = _mm256_sub_pd(_mm256_mul_pd(cz, ax), _mm256_mul_pd(cx, az));
    const __m256d xz = _mm256_sub_pd(_mm256_mul_pd(cx, ay), _mm256_mul_pd(cy, ax));
    const __m256d x2 =
        _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(xx, xx), _mm256_mul_pd(xy, xy)), _mm256_mul_pd(xz, xz));
    const __m256d xn =
        _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(xx, nx), _mm256_mul_pd(xy, ny)), _mm256_mul_pd(xz, nz));
    const __m256d ac =
        _mm256_add_pd(_mm256_add_pd(_mm256_mul_pd(ax, cx), _mm256_mul_pd(ay, cy)), _mm256_mul_pd(az, cz));
    const __m256d good = _mm256_cmp_pd(x2, zero, _CMP_GT_OQ);
    const __m256d len = _mm256_sqrt_pd(_mm256_blendv_pd(one, x2, good));
    const __m256d gamma = Sleef_atan2d4_u10(len, ac);
    const __m256d t = _mm256_mul_pd(gamma, _mm256_div_pd(xn, len));
    s = _mm256_add_pd(s, _mm256_and_pd(t, good));
    ax = cx, ay = cy, az = cz;
  }
  _mm256_storeu_pd(sum, s);
  return unsigned(_mm256_movemask_pd(above));
}

}  // namespace penumbra

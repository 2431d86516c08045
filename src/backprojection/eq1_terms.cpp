#include "backprojection/eq1_terms.h"

#include <emmintrin.h>
#include <sleef.h>

#include <algorithm>

#include "backprojection/face_backprojection.h"

namespace penumbra {

namespace {

// Lanes h, h + 1 of eq1_loop_sums (the same operations as the AVX2 lanes, in the same order).
unsigned loop_sums_pair(const double* vx, const double* vy, const double* vz, size_t m, const double* p,
                        const double* n, const double* hp, double* sum, size_t h) {
  const __m128d px = _mm_loadu_pd(p + h), py = _mm_loadu_pd(p + 4 + h), pz = _mm_loadu_pd(p + 8 + h);
  const __m128d nx = _mm_loadu_pd(n + h), ny = _mm_loadu_pd(n + 4 + h), nz = _mm_loadu_pd(n + 8 + h);
  const __m128d zero = _mm_setzero_pd(), one = _mm_set1_pd(1.0);
  const __m128d hh = _mm_loadu_pd(hp + h);
  __m128d s = _mm_loadu_pd(sum + h), above = _mm_castsi128_pd(_mm_set1_epi64x(-1));
  const __m128d a0x = _mm_sub_pd(_mm_loadu_pd(vx + h), px), a0y = _mm_sub_pd(_mm_loadu_pd(vy + h), py),
                a0z = _mm_sub_pd(_mm_loadu_pd(vz + h), pz);
  __m128d ax = a0x, ay = a0y, az = a0z;
  for (size_t i = 0; i < m; ++i) {
    const __m128d vi = _mm_add_pd(
        _mm_add_pd(_mm_mul_pd(nx, _mm_loadu_pd(vx + 4 * i + h)), _mm_mul_pd(ny, _mm_loadu_pd(vy + 4 * i + h))),
        _mm_mul_pd(nz, _mm_loadu_pd(vz + 4 * i + h)));
    above = _mm_and_pd(above, _mm_cmpge_pd(_mm_sub_pd(vi, hh), zero));
    __m128d cx = a0x, cy = a0y, cz = a0z;
    if (i + 1 < m) {
      cx = _mm_sub_pd(_mm_loadu_pd(vx + 4 * (i + 1) + h), px);
      cy = _mm_sub_pd(_mm_loadu_pd(vy + 4 * (i + 1) + h), py);
      cz = _mm_sub_pd(_mm_loadu_pd(vz + 4 * (i + 1) + h), pz);
    }
    const __m128d xx = _mm_sub_pd(_mm_mul_pd(cy, az), _mm_mul_pd(cz, ay));
    const __m128d xy = _mm_sub_pd(_mm_mul_pd(cz, ax), _mm_mul_pd(cx, az));
    const __m128d xz = _mm_sub_pd(_mm_mul_pd(cx, ay), _mm_mul_pd(cy, ax));
    const __m128d x2 = _mm_add_pd(_mm_add_pd(_mm_mul_pd(xx, xx), _mm_mul_pd(xy, xy)), _mm_mul_pd(xz, xz));
    const __m128d xn = _mm_add_pd(_mm_add_pd(_mm_mul_pd(xx, nx), _mm_mul_pd(xy, ny)), _mm_mul_pd(xz, nz));
    const __m128d ac = _mm_add_pd(_mm_add_pd(_mm_mul_pd(ax, cx), _mm_mul_pd(ay, cy)), _mm_mul_pd(az, cz));
    const __m128d good = _mm_cmpgt_pd(x2, zero);
    const __m128d len = _mm_sqrt_pd(_mm_or_pd(_mm_and_pd(good, x2), _mm_andnot_pd(good, one)));
    const __m128d gamma = Sleef_atan2d2_u10(len, ac);
    const __m128d t = _mm_mul_pd(gamma, _mm_div_pd(xn, len));
    s = _mm_add_pd(s, _mm_and_pd(t, good));
    ax = cx, ay = cy, az = cz;
  }
  _mm_storeu_pd(sum + h, s);
  return unsigned(_mm_movemask_pd(above)) << h;
}

}  // namespace

unsigned eq1_loop_sums_sse2(const double* vx, const double* vy, const double* vz, size_t m, const double* p,
                            const double* n, const double* h, double* sum) {
  return loop_sums_pair(vx, vy, vz, m, p, n, h, sum, 0) | loop_sums_pair(vx, vy, vz, m, p, n, h, sum, 2);
}

bool eq1_avx2_supported() {
  // The CPU does not change while the process runs: asked once.
  static const bool supported = __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
  return supported;
}

unsigned eq1_loop_sums(const double* vx, const double* vy, const double* vz, size_t m, const double* p, const double* n,
                       const double* h, double* sum) {
  return eq1_avx2_supported() ? eq1_loop_sums_avx2(vx, vy, vz, m, p, n, h, sum)
                              : eq1_loop_sums_sse2(vx, vy, vz, m, p, n, h, sum);
}

void eq1_factors(const BackprojectionEvaluator& eval, const FaceBackprojection& bp, const Vec3* P, const Vec3* n,
                 int count, double* F, BpScratch& s) {
  int live[4], nl = 0;  // the points in front of the emitter's plane
  for (int j = 0; j < count; ++j) {
    F[j] = 0.0;
    if (bp.empty()) continue;
    const Emitter& em = eval.scene().emitters[bp.emitter];
    if (em.normal.dot(P[j]) - em.offset > 0) live[nl++] = j;
  }
  if (!nl) return;
  const Emitter& em = eval.scene().emitters[bp.emitter];
  // Lane l holds live point l; lanes past the last live point repeat it (their sums unused).
  const auto point_of = [&](int l) { return live[std::min(l, nl - 1)]; };
  alignas(32) double p[12], nn[12], sum[4] = {0, 0, 0, 0}, h[4];
  for (int l = 0; l < 4; ++l) {
    const int j = point_of(l);
    for (int c = 0; c < 3; ++c) p[4 * c + l] = P[j][c], nn[4 * c + l] = n[j][c];
    h[l] = n[j].dot(P[j]);
  }
  // The element positions of every lane, by coordinate (x block, y block, z block).
  const size_t ne = bp.elements.size();
  s.lanes.resize(12 * ne);
  double* v[3] = {s.lanes.data(), s.lanes.data() + 4 * ne, s.lanes.data() + 8 * ne};
  for (size_t i = 0; i < ne; ++i) {
    const BpElement& el = bp.elements[i];
    if (el.type == BpElement::Type::EmitterVertex) {
      const Vec3& q = em.vertices[size_t(el.a)];
      for (int c = 0; c < 3; ++c) std::fill_n(v[c] + 4 * i, 4, q[c]);
      continue;
    }
    for (int l = 0; l < 4; ++l) {
      const Vec3 q =
          l < nl ? eval.position(bp.emitter, el, P[live[l]])
                 : Vec3(v[0][4 * i + size_t(nl - 1)], v[1][4 * i + size_t(nl - 1)], v[2][4 * i + size_t(nl - 1)]);
      for (int c = 0; c < 3; ++c) v[c][4 * i + size_t(l)] = q[c];
    }
  }
  const auto position = [&](int i, int l) {
    return Vec3(v[0][4 * size_t(i) + size_t(l)], v[1][4 * size_t(i) + size_t(l)], v[2][4 * size_t(i) + size_t(l)]);
  };
  const unsigned all = (1u << nl) - 1;
  for (int k = 0; k < bp.loops(); ++k) {
    const int b = bp.loop_begin(k), e = bp.loop_end[k];
    // Lanes whose loop lies wholly on the receiving side of the horizon take it unclipped.
    unsigned whole = 0;
    if (e - b >= 3) {
      alignas(32) double t[4] = {sum[0], sum[1], sum[2], sum[3]};
      whole = eq1_loop_sums(v[0] + 4 * b, v[1] + 4 * b, v[2] + 4 * b, size_t(e - b), p, nn, h, t) & all;
      for (int l = 0; l < nl; ++l)
        if (whole >> l & 1) sum[l] = t[l];
    }
    if (whole == all) continue;
    // The others one at a time: the loop clipped to the horizon (as geometry/irradiance.cpp),
    // evaluated in every lane of a batch of its own.
    for (int l = 0; l < nl; ++l) {
      if (whole >> l & 1) continue;
      const Vec3& nl3 = n[live[l]];
      s.clip.clear();
      for (int i = b; i < e; ++i) {
        const Vec3 a = position(i, l), c = position(i + 1 < e ? i + 1 : b, l);
        const double da = nl3.dot(a) - h[l], dc = nl3.dot(c) - h[l];
        if (da >= 0) s.clip.push_back(a);
        if ((da >= 0) != (dc >= 0)) s.clip.push_back(a + (da / (da - dc)) * (c - a));
      }
      const size_t m = s.clip.size();
      if (m < 3) continue;
      s.clip_lanes.resize(12 * m);
      double* w[3] = {s.clip_lanes.data(), s.clip_lanes.data() + 4 * m, s.clip_lanes.data() + 8 * m};
      alignas(32) double p1[12], n1[12], h1[4], t[4];
      for (int r = 0; r < 4; ++r) {
        for (size_t i = 0; i < m; ++i)
          for (int c = 0; c < 3; ++c) w[c][4 * i + size_t(r)] = s.clip[i][c];
        for (int c = 0; c < 3; ++c) p1[4 * c + r] = p[4 * c + l], n1[4 * c + r] = nn[4 * c + l];
        h1[r] = h[l], t[r] = sum[l];
      }
      eq1_loop_sums(w[0], w[1], w[2], m, p1, n1, h1, t);
      sum[l] = t[0];
    }
  }
  for (int l = 0; l < nl; ++l) F[live[l]] = 0.5 * sum[l];
}

}  // namespace penumbra

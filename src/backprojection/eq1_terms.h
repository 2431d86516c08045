// Lambert's polygon formula (paper Eq. 1; geometry/irradiance.h) over a backprojection instance,
// the innermost loop of the mesh method's shading, at up to four points at once (SIMD lanes =
// points: the pixels that see one face of the discontinuity mesh share its lists, §5.1). Per
// edge (v_i, v_i+1) of a loop seen from P, with a = v_i - P, c = v_i+1 - P and x = c x a,
//
//     term = atan2(|x|, a.c) * (x.n / |x|),
//
// summed over the loops' edges in order (an edge with |x| = 0, P on its line, adds nothing).
// The square roots, divisions and atan2s are AVX2 (four points) where the CPU has AVX2 and FMA,
// else SSE2 (two and two): correctly rounded square root and division, SLEEF's vector atan2
// (within 1 ulp, as libm's), no contraction. Lanes never mix, so a point's value does not depend
// on which points share its batch, nor on its lane: every evaluation of a point gives the same
// bits (an image's pixels do not depend on how its rows are cut, nor on the thread count).
#pragma once
#include <cstddef>

#include "geometry/vec.h"

namespace penumbra {

struct FaceBackprojection;
class BackprojectionEvaluator;
struct BpScratch;

// The edge sums of one loop seen from four points: vertex i of lane j is
// (vx, vy, vz)[4 i + j] (m vertices, m >= 1), lane j's point p[4 c + j] and normal n[4 c + j]
// for coordinate c. Adds each edge's term to sum[j], in edge order. Returns the lanes (bit j)
// whose every vertex lies on the receiving side of the horizon, n.v - h[j] >= 0 (the others'
// sums count the loop unclipped).
unsigned eq1_loop_sums(const double* vx, const double* vy, const double* vz, size_t m, const double* p, const double* n,
                       const double* h, double* sum);

// Eq. 1 factors F = irradiance / radiance of `bp`'s instances at points P[j] with receiver
// normals n[j], j < count (1 .. 4): 0 behind the emitter's plane or for an empty backprojection;
// each loop horizon-clipped (Sutherland–Hodgman against n.x >= n.P) where it dips below the
// receiver's plane. BackprojectionEvaluator::factor is this at one point.
void eq1_factors(const BackprojectionEvaluator& eval, const FaceBackprojection& bp, const Vec3* P, const Vec3* n,
                 int count, double* F, BpScratch& scratch);

// The two implementations of eq1_loop_sums (exposed for the tests). The AVX2 one may only be
// called where eq1_avx2_supported().
unsigned eq1_loop_sums_sse2(const double* vx, const double* vy, const double* vz, size_t m, const double* p,
                            const double* n, const double* h, double* sum);
unsigned eq1_loop_sums_avx2(const double* vx, const double* vy, const double* vz, size_t m, const double* p,
                            const double* n, const double* h, double* sum);
bool eq1_avx2_supported();

}  // namespace penumbra

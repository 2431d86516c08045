// Exact irradiance from a polygon of uniform radiance: Lambert's polygon formula, the paper's
// Eq. 1 (Drettakis & Fiume 1994 §2; [BaRW89]),
//
//     E(P) = L * F,   F = (1/2) * sum_i gamma_i cos(delta_i),
//
// where gamma_i is the angle at P subtended by the edge (v_i, v_{i+1}) and delta_i the angle
// between the receiver normal n and the plane (P, v_i, v_{i+1}). Convention: the returned factor F
// is pi times the point-to-polygon form factor, so for a fully visible polygon F = pi * F_dA->A
// and E = L * F (L the radiance, W m^-2 sr^-1 -> E in W m^-2). The paper prints the sum without
// the 1/2 (it is proportional); we keep the 1/2 so E = L * F exactly.
//
// Orientation: the sum is signed. A polygon counter-clockwise about its normal, with P on the
// side its normal points to ("facing P"), gives F > 0; the same polygon seen from behind, or a
// clockwise loop, gives F < 0. That sign is what makes holes subtract.
//
// Horizon: the formula integrates cos(theta) over the polygon's solid angle, which is only the
// irradiance when the whole polygon lies above P's tangent plane. Every polygon is therefore
// first clipped to the half-space (x - P).n >= 0 (Sutherland–Hodgman on that one plane).
// Edges the clip lays on the horizon are not special: their plane (P, v_i, v_{i+1}) is P's
// tangent plane, so cos(delta) = +-1 and they contribute +-gamma_i / 2, closing the solid angle.
//
// Robustness (NOTES §4): gamma_i = atan2(|a x b|, a.b), never acos. An edge whose endpoints are
// collinear with P (including zero-length edges and P on a vertex) has an undefined plane and
// contributes 0; the contribution of every other edge is bounded, so no NaN arises. A point P on
// the polygon's own plane (within 1e-12 of the polygon's size) gets F = 0: the polygon subtends
// no solid angle from there (and an emitter emits nothing along its own plane).
//
// Rounding (`rounding`, optional: the verifier's absolute scale, docs/ARCHITECTURE.md,
// Verifier): each function adds to *rounding an estimate of F's absolute rounding error in
// double, (u/2) sum_i (1 + gamma_i) over the edges it sums plus (u/2) per vertex of the polygon
// as given (u = 2^-53). An edge's term has an absolute error of a few u whatever its size: its
// cross product b x a cancels when the edge is short or far (|x| ~ gamma |a||b| while its
// rounding is ~u |a||b|), so gamma_i and the plane's direction are known to ~u, not to ~u
// gamma_i; larger edges add ~u gamma_i. The vertex term covers the input's own rounding and the
// horizon clip (a loop that just touches the horizon clipped away here, kept as a rounding
// sliver in another evaluation). It is the scale, not a proven bound: where the edge terms
// cancel (a receiver whose plane cuts the polygon, F ~ 1e-16 of sum gamma_i) double Eq. 1 is
// within ~0.3 of it of a 50-digit evaluation (random solids, tests/events).
#pragma once
#include <vector>

#include "geometry/vec.h"

namespace penumbra {

// F for one polygon (convex or not, any orientation, any size >= 3), horizon-clipped.
double polygon_irradiance_factor(const std::vector<Vec3>& poly, const Vec3& P, const Vec3& n,
                                 double* rounding = nullptr);

// The same without horizon clipping: the raw signed sum (1/2) sum gamma_i cos(delta_i).
// Only correct when the polygon lies entirely in (x - P).n >= 0; exposed for tests.
double polygon_irradiance_factor_unclipped(const std::vector<Vec3>& poly, const Vec3& P, const Vec3& n,
                                           double* rounding = nullptr);

// A planar polygon with holes: outer boundary plus hole boundaries (all in one plane).
struct PolygonWithHoles {
  std::vector<Vec3> outer;
  std::vector<std::vector<Vec3>> holes;
};

// F(outer) minus F of each hole, each loop horizon-clipped on its own (clipping is linear in the
// region, so this is F of the clipped region). Holes may be given in either orientation: a hole
// oriented like the outer loop is subtracted, one oriented opposite (the usual
// clockwise-hole convention) is added, which subtracts its area as well.
double polygon_irradiance_factor(const PolygonWithHoles& poly, const Vec3& P, const Vec3& n,
                                 double* rounding = nullptr);

// F of a one-sided emitting polygon (plane normal . x = offset, emitting towards `normal`):
// F(vertices), and 0 when P is behind or on that plane (it emits on its front side only).
double emitter_irradiance_factor(const std::vector<Vec3>& vertices, const Vec3& normal, double offset, const Vec3& P,
                                 const Vec3& n);

}  // namespace penumbra

// Exact predicates on the conic arcs of the receiver mesh (§3.1, §3.3.2: the traces of EEE
// quadrics kept symbolically). An arc's stored doubles (its conic's six coefficients) are exact
// rationals, and so is any double x. On an x-monotone arc the y at x is the
// branch's root of the quadratic in y, (-B + branch sqrt(D)) / 2c with B = b x + e,
// C = (a x + d) x + f, D = B^2 - 4 c C (or -C / B when c == 0): a number alpha + beta sqrt(D) with
// rational alpha, beta, D. Comparing two such numbers (or one with a double) is decided exactly
// by squaring twice, in rational arithmetic (GMP), as CGAL's conic traits compare algebraic
// numbers of degree 2. Callers filter in double first (rounding bounds in curve.cpp) and come
// here only when the filter cannot decide.
#pragma once
#include <vector>

#include "mesh/conic.h"

namespace penumbra {

namespace exact {

// The sign of y1 - y2, y1 the y of q1's branch br1 at x and y2 that of q2's branch br2 (see
// Conic::y_at for the branch). False (sign untouched) when either branch has no point at x
// (D < 0, or c = 0 and B = 0).
bool compare_branch_y(const Conic& q1, int br1, const Conic& q2, int br2, double x, int* sign);
// The sign of y(x) - y0 for q's branch br.
bool compare_branch_y(const Conic& q, int br, double x, double y0, int* sign);
// A distinct real root of the resultant in x of two conics (an x where they meet, on any of
// their branches), with the exact sign of y1 - y2 of two given branches just left and right of
// it (between it and its neighbouring roots, or the range's ends; 0 where a branch has no point
// there). The sign of y1 - y2 can change only at such a root, so a root with left and right of
// opposite signs is a crossing of the two branches however close the roots lie.
struct BranchRoot {
  double x = 0;  // nearest double to the root (within a few ulps)
  int left = 0, right = 0;
};
// The roots in (x0, x1), isolated by a Sturm sequence of the resultant (integer
// pseudo-remainders) and refined by bisection, in increasing order; `hints` (double estimates
// of roots, may be wrong or missing) only speed the refinement. False when the resultant
// vanishes identically (proportional conics).
bool branch_roots(const Conic& q1, int br1, const Conic& q2, int br2, double x0, double x1,
                  const std::vector<double>& hints, std::vector<BranchRoot>& out);
// The sign of q's discriminant in y at x, (b x + e)^2 - 4 c (a x^2 + d x + f): whether q has
// points at x. Filtered: the double value where it exceeds its rounding bound, else exact.
int sign_discriminant_at(const Conic& q, double x);
// The x of q's vertical tangents: the real roots of its discriminant in y, a quadratic in x
// (none when c = 0), in increasing order (a double root twice); returns how many. Filtered: the
// double roots where the quadratic's discriminant exceeds its rounding bound, else that
// discriminant's exact sign decides how many, and the roots come from its exact value. Two
// vertical tangents 5e-10 apart (a conic nearly linear in y, c ~ 1e-17: an EEE trace) were none
// in double, the branch ran on across the gap between them, and y jumping from -1e12 to +1e12
// there looked like a crossing (rotated builtin:2desks: "edge ends lie in different faces").
int vertical_tangents(const Conic& q, double* roots);

}  // namespace exact
}  // namespace penumbra

// Conics in a receiver's 2D frame (§3.3 of Drettakis & Fiume 1994): the trace of an EEE ruled
// quadric on the receiver plane is a conic  a x^2 + b xy + c y^2 + d x + e y + f = 0.  It is kept
// symbolically (these six coefficients) and split into x-monotone arcs, as CGAL's conic traits
// do: on an x-monotone arc, y is a single root of the quadratic in y, selected by a fixed branch
// sign, so the arc is parameterized monotonically by x.
#pragma once
#include <vector>

#include "geometry/vec.h"

namespace penumbra {

class Curve;

struct Conic {
  double a = 0, b = 0, c = 0, d = 0, e = 0, f = 0;

  double eval(const Vec2& p) const {
    const double x = p.x(), y = p.y();
    return (a * x + b * y + d) * x + (c * y + e) * y + f;
  }
  Vec2 grad(const Vec2& p) const { return Vec2(2 * a * p.x() + b * p.y() + d, b * p.x() + 2 * c * p.y() + e); }
  // Scaled so the largest |coefficient| is 1 (predicates and tolerances see a fixed scale).
  Conic normalized() const;
  // Same zero set where the coordinates are at most `extent` in magnitude: proportional
  // coefficients to relative tolerance tol, each weighted by the size of its monomial there
  // (a, b, c by extent², d, e by extent, f by 1). Bare coefficients have different units: at
  // coordinates ~1e6 the quadratic terms of any two conics are ~1e-12 of f, and an ellipse and
  // a hyperbola crossing there were "the same curve" (their crossing dropped, found by fuzz_mesh).
  bool same_curve(const Conic& o, double tol = 1e-12, double extent = 1.0) const;
  // Discriminant in y at x: (b x + e)^2 - 4 c (a x^2 + d x + f). Real points iff >= 0.
  double discriminant_at(double x) const {
    const double bb = b * x + e, cc = (a * x + d) * x + f;
    return bb * bb - 4 * c * cc;
  }
  // The y of branch `branch` (+1/-1: sign of the square root in (-B + s sqrt(D)) / 2C) at x.
  // For c == 0 the conic has one y per x (branch ignored). Numerically stable form.
  bool y_at(double x, int branch, double* y) const;

  // Ellipse with centre, semi-axes rx, ry, rotated by angle (radians) from +x.
  static Conic ellipse(const Vec2& center, double rx, double ry, double angle = 0.0);
  // Image of conic q under the rigid motion p -> R(angle) p + t.
  Conic transformed(double angle, const Vec2& t) const;
};

// All x-monotone arcs of q inside the axis-aligned box [lo, hi]: the conic is split at its
// vertical tangents, at vertical asymptotes and where it leaves the box, so every arc is bounded
// and can be inserted as it is (insert() clips it to the receiver polygon).
std::vector<Curve> x_monotone_arcs(const Conic& q, const Vec2& lo, const Vec2& hi);

// The part of q from p0 to p1 (points on q, e.g. E_eEE end points at tagged vertices, §3.3.1)
// that passes through `through`, as x-monotone arcs in order from p0 to p1, traced inside the
// box [lo, hi]. Empty if the conic leaves the box between them on that side, or if a point is
// farther than `tol` (relative to the box diagonal) from the conic.
std::vector<Curve> conic_arc_between(const Conic& q, const Vec2& p0, const Vec2& p1, const Vec2& through,
                                     const Vec2& lo, const Vec2& hi, double tol = 1e-7);

}  // namespace penumbra

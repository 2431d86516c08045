// Curves of the receiver mesh (§3.1 "Augmenting the mesh to include curved edges"): a line
// segment or an x-monotone conic arc, stored symbolically. A curve runs from source() to
// target(); its monotone parameter u in [0, 1] is the segment's affine parameter, or, for an
// arc, x rescaled so u = 0 at the source and u = 1 at the target. This is the geometry layer
// (CGAL's "traits"): the mesh's topology never looks inside a curve except through these calls.
#pragma once
#include <vector>

#include "geometry/vec.h"
#include "mesh/conic.h"

namespace penumbra {

struct Box2 {
  Vec2 lo = Vec2::Constant(std::numeric_limits<double>::infinity());
  Vec2 hi = Vec2::Constant(-std::numeric_limits<double>::infinity());
  void extend(const Vec2& p) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  Box2 inflated(double r) const { return {lo - Vec2::Constant(r), hi + Vec2::Constant(r)}; }
  bool overlaps(const Box2& o) const {
    return lo.x() <= o.hi.x() && o.lo.x() <= hi.x() && lo.y() <= o.hi.y() && o.lo.y() <= hi.y();
  }
  double diagonal() const { return (hi - lo).norm(); }
};

class Curve {
 public:
  enum class Kind : unsigned char { Segment, Arc };

  Curve() = default;
  static Curve segment(const Vec2& s, const Vec2& t);
  // x-monotone arc of q from s to t (s.x != t.x) on the given branch (see Conic::y_at).
  static Curve arc(const Conic& q, const Vec2& s, const Vec2& t, int branch);
  // The same, choosing the branch whose y at hint.x is nearest hint.y (hint strictly between).
  static Curve arc_through(const Conic& q, const Vec2& s, const Vec2& t, const Vec2& hint);

  Kind kind() const { return kind_; }
  bool is_segment() const { return kind_ == Kind::Segment; }
  bool is_arc() const { return kind_ == Kind::Arc; }
  const Vec2& source() const { return s_; }
  const Vec2& target() const { return t_; }
  const Conic& conic() const { return q_; }
  int branch() const { return branch_; }
  double xmin() const { return std::min(s_.x(), t_.x()); }
  double xmax() const { return std::max(s_.x(), t_.x()); }

  Curve reversed() const;
  // The piece between parameters u0 < u1 or u0 > u1 (direction kept), with endpoints p0, p1
  // (the mesh vertices there, possibly snapped).
  Curve sub(const Vec2& p0, const Vec2& p1) const;
  Vec2 point_at(double u) const;
  Vec2 midpoint() const { return point_at(0.5); }
  // y on the curve at x (x-monotone curves; for a vertical segment, its lower y).
  double y_at_x(double x) const;
  // The sign of y_at_x(x) - y0 (x within the x-range): for an arc, the double y where it lies
  // farther from y0 than its rounding, else exactly (exact::compare_branch_y on the stored
  // coefficients); at an end's x the stored end point (a vertex, possibly snapped).
  int compare_y_at_x(double x, double y0) const;
  // The sign of y_a - y_b of two arcs at an x inside both x-ranges, filtered the same way; 0
  // where they meet there (or either branch has no point at x).
  static int compare_y_at_x(const Curve& a, const Curve& b, double x);
  // Unit tangent of travel leaving the source (at_source) or leaving the target backwards.
  Vec2 tangent_out(bool at_source) const;
  // Signed curvature (+ = turning left) of that same travel direction.
  double curvature_out(bool at_source) const;
  Box2 bbox() const;
  // Distance from p to the curve; *u receives the parameter of the nearest point.
  double distance(const Vec2& p, double* u) const;
  // Integral of y dx from source to target (exact for segments, adaptive Gauss-Legendre on a
  // smoothstep substitution for arcs, which removes the sqrt singularity at vertical tangents).
  double integral_y_dx() const;
  // x of the points of the curve on the horizontal line y (ends excluded if not crossed).
  void xs_at_y(double y, std::vector<double>& out) const;
  // Same supporting curve (segments always; arcs: same conic and branch).
  bool same_support(const Curve& o) const;
  // Points along the curve, source to target inclusive (n+1 points for arcs, 2 for segments).
  void polyline(std::vector<Vec2>& out, int n_per_arc = 32, bool include_source = true) const;
  double length_estimate() const;

 private:
  Kind kind_ = Kind::Segment;
  Vec2 s_ = Vec2::Zero(), t_ = Vec2::Zero();
  Conic q_;
  int branch_ = 1;
};

// A point where two curves meet: parameter on each and the constructed point (double).
struct CurveHit {
  double ua = 0, ub = 0;
  Vec2 p = Vec2::Zero();
  // The curves meet at a small angle here (|sin| < 1e-3): the point is ill-conditioned (a
  // tangency is only known to ~sqrt(ulp)), so the mesh snaps it with a larger radius.
  bool tangent = false;
};
// Points where a and b cross or touch, computed on the symbolic forms: segment-segment by exact
// orientation signs (proper crossings only; touching configurations are left to the mesh's
// snapping, which sees them as distance-zero); segment-arc by the quadratic along the segment;
// arc-arc by the real roots of the quartic resultant in x, refined by 2D Newton on both conics.
// Curves on the same conic (overlaps) report nothing.
// The frame of the curves intersected: the x-range they all lie in and the sizes tolerances are
// relative to (the receiver's bounding box: its diagonal, its coordinates' magnitude).
// Arc-arc hits are those of the arcs' supporting branches over that range, restricted to the
// arcs, so an arc's pieces meet another curve at exactly the points the whole arc does.
struct CurveFrame {
  double xlo = 0, xhi = 0, size = 1, extent = 1;
  static CurveFrame of(const Box2& box);
};
void intersect(const Curve& a, const Curve& b, const CurveFrame& frame, std::vector<CurveHit>& out);
// The same in the frame of the two curves' bounding box.
void intersect(const Curve& a, const Curve& b, std::vector<CurveHit>& out);

}  // namespace penumbra

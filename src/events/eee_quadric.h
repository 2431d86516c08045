// The ruled quadric of three scene edges (§3.3.2 of Drettakis & Fiume 1994, Eq. 2 and 3).
//
// The lines meeting three pairwise skew lines L1, L2, L3 sweep a doubly ruled quadric (a
// hyperboloid of one sheet, or a hyperbolic paraboloid when the three are parallel to one plane;
// NOTES §3). Through each point Q(t) = a1 + t (b1 - a1) of the first line passes one ruling: the
// line of the planes (Q, L2) and (Q, L3). An EEE event happens only where the ruling meets the
// interiors of all three *segments* — the valid region, a set of intervals of the first-edge
// parameter t. On a plane (a receiver, or the emitter) the quadric leaves a conic, kept
// symbolically in the plane's frame as the receiver mesh stores curves (mesh/conic.h).
//
// Eq. 2 comes here as a product of linear forms. With d_i the directions and p_i points of the
// lines, a point X lies on a ruling through L1 exactly when the planes (X, L2) and (X, L3) meet in
// a line coplanar with L1; expanding that coplanarity with triple products gives
//   Q(X) = [(d1 x d2).(X - p2)] [((p3 - p1) x d3).(X - p3)]
//        - [(d1 x d3).(X - p3)] [((p2 - p1) x d2).(X - p2)],
// which vanishes on all three lines and is of degree two. Everything is computed relative to the
// centroid of the six end points, so coordinates far from the origin lose no digits.
#pragma once
#include <array>
#include <optional>
#include <vector>

#include "geometry/vec.h"
#include "mesh/conic.h"
#include "mesh/frame.h"

namespace penumbra {

struct Segment3 {
  Vec3 a, b;
};

// A closed interval of the first-edge parameter.
struct ParamInterval {
  double lo = 0, hi = 0;
};

// The ruling through the first edge's point at t: where it meets the three lines, with the
// parameters of those points on the segments (s on e2, r on e3; all three in [0, 1] inside).
struct Ruling {
  double t = 0, s = 0, r = 0;
  Vec3 on_e1, on_e2, on_e3;
  Vec3 direction() const { return on_e3 - on_e1; }
};

class EeeQuadric {
 public:
  // The quadric of three segments whose lines are pairwise skew; nullopt when two of them are
  // parallel or meet (relative to the segments' lengths), where no proper EEE surface exists.
  static std::optional<EeeQuadric> of(const Segment3& e1, const Segment3& e2, const Segment3& e3);

  const std::array<Segment3, 3>& edges() const { return e_; }

  // Q(X) (Eq. 2), with the scale of the product of the linear forms; its sign tells the side.
  double eval(const Vec3& x) const;
  // A bound on the rounding of eval at x: the sum of the absolute values of the two products
  // (a relative test |eval| <= eps * magnitude means "on the quadric to eps").
  double magnitude(const Vec3& x) const;
  // Both at once, the same bits as eval(x) and magnitude(x): {value, magnitude}.
  std::array<double, 2> eval_with_magnitude(const Vec3& x) const;
  // The ten coefficients of Eq. 2 in world coordinates, in the paper's order
  // A x^2 + B y^2 + C z^2 + D yz + E xz + F xy + G x + H y + I z + J.
  std::array<double, 10> coefficients() const;

  // The first-edge parameter of a point P on the quadric (Eq. 3): the ruling through P is the
  // line of the planes (P, e2) and (P, e3) (one plane alone when P lies on e2 or e3), met with
  // e1's line. nullopt where that ruling is parallel to e1 (t at infinity).
  std::optional<double> first_edge_parameter(const Vec3& p) const;

  // The ruling through e1's point at t (t need not be in [0, 1]); nullopt where it is parallel
  // to e2 or e3 (it meets that line at infinity).
  std::optional<Ruling> ruling(double t) const;

  // The valid region: the t in [0, 1] whose ruling meets the interiors of e2 and e3, as sorted
  // disjoint intervals (the paper's intersection of the t-intervals of e2's and e3's ends).
  const std::vector<ParamInterval>& valid() const { return valid_; }
  bool is_valid(double t) const;

  // The trace on the plane of `frame` as a conic in its (u, v) coordinates (the receiver's 2-D
  // frame, §3.3.2 "keeping only the terms not containing z"), normalized.
  Conic trace(const ReceiverFrame& frame) const;

  // Where the ruling at t meets the plane of `frame`, in its 2-D coordinates; nullopt when the
  // ruling is parallel to the plane.
  std::optional<Vec2> ruling_on_plane(double t, const ReceiverFrame& frame) const;

  // Does the valid part of the quadric meet the polygon `outline` (2-D, in the frame's
  // coordinates, either orientation, simple) lying in the plane of `frame`? This is the
  // identification test of §3.3.2 for the emitter polygon: a triple whose valid rulings all
  // miss the emitter gives no event.
  bool valid_part_meets(const ReceiverFrame& frame, const std::vector<Vec2>& outline) const;

 private:
  // A linear form f(Y) = w.Y - w0 in centred coordinates Y = X - origin_.
  struct Linear {
    Vec3 w = Vec3::Zero();
    double w0 = 0;
    double operator()(const Vec3& y) const { return w.dot(y) - w0; }
  };
  // s(t) or r(t): the parameter on e2 or e3 of the ruling through e1(t), a Moebius map
  // (num0 + num1 t) / (den0 + den1 t).
  struct Moebius {
    double num0 = 0, num1 = 0, den0 = 0, den1 = 0;
    std::optional<double> operator()(double t) const;
  };

  EeeQuadric() = default;
  void compute_valid_region();

  std::array<Segment3, 3> e_;
  Vec3 origin_ = Vec3::Zero();
  std::array<Vec3, 3> p_, d_;  // centred start points and directions of the three lines
  Linear f1_, f2_, f3_, f4_;   // Q = f1 f2 - f3 f4
  Eigen::Matrix3d m_;          // Q(Y) = Y^T M Y + 2 g.Y + k in centred coordinates
  Vec3 g_;
  double k_ = 0;
  Moebius s_of_t_, r_of_t_;
  std::vector<ParamInterval> valid_;
};

}  // namespace penumbra

// The two polynomial interpolants of paper §5.2 (Fig. 10b), on a receiver's 2-D frame.
//
//  * TensorInterpolant: a tensor-product Lagrange interpolant of degree n in each direction on an
//    axis-aligned rectangle, for the regular regions of unoccluded illumination ([DrFi93]: the
//    degree is chosen per domain, see interpolants.h). Its (n+1)^2 nodes are the tensor grid of
//    Chebyshev–Gauss–Lobatto points of each side (the ends are nodes, so neighbouring domains
//    agree at shared corners, and the Lebesgue constant grows only like log n, unlike equispaced
//    nodes); it is evaluated in the second barycentric form (Berrut & Trefethen 2004), which is
//    stable for any n.
//  * QuadraticTriangle: the 6-node quadratic Lagrange triangle (corners and edge midpoints), for
//    the penumbral faces and the light regions outside the tensor-product domains.
//
// Both reproduce every polynomial of their degree exactly (tests/render/interp_test.cpp).
#pragma once
#include <array>
#include <functional>
#include <vector>

#include "geometry/vec.h"

namespace penumbra {

struct Rect2 {
  Vec2 lo = Vec2::Zero(), hi = Vec2::Zero();
  Vec2 size() const { return hi - lo; }
  Vec2 centre() const { return 0.5 * (lo + hi); }
  bool contains(const Vec2& p, double tol = 0) const {
    return p.x() >= lo.x() - tol && p.x() <= hi.x() + tol && p.y() >= lo.y() - tol && p.y() <= hi.y() + tol;
  }
};

class TensorInterpolant {
 public:
  TensorInterpolant() = default;
  // Degree n >= 1 in x and y; f gives the node values.
  TensorInterpolant(const Rect2& domain, int degree, const std::function<double(const Vec2&)>& f);
  // Chebyshev–Gauss–Lobatto points of [a, b] for degree n (n + 1 points, increasing).
  static std::vector<double> nodes(double a, double b, int n);

  double operator()(const Vec2& p) const;
  const Rect2& domain() const { return domain_; }
  int degree() const { return n_; }
  Vec2 node(int i, int j) const { return Vec2(xs_[i], ys_[j]); }
  double value(int i, int j) const { return values_[size_t(j) * (n_ + 1) + i]; }

 private:
  Rect2 domain_;
  int n_ = 0;
  std::vector<double> xs_, ys_, w_;  // nodes per axis; barycentric weights (same for both axes)
  std::vector<double> values_;       // row-major: [j * (n + 1) + i] at (xs[i], ys[j])
};

class QuadraticTriangle {
 public:
  QuadraticTriangle() = default;
  // Corners a, b, c (any orientation, non-degenerate); f gives the node values at the corners
  // and at the midpoints of ab, bc, ca.
  QuadraticTriangle(const Vec2& a, const Vec2& b, const Vec2& c, const std::function<double(const Vec2&)>& f);

  // Node k: 0..2 the corners, 3..5 the midpoints of ab, bc, ca.
  Vec2 node(int k) const;
  double value(int k) const { return v_[k]; }
  const Vec2& corner(int k) const { return p_[k]; }
  // Barycentric coordinates of p (they sum to 1; all >= 0 inside).
  std::array<double, 3> barycentric(const Vec2& p) const;
  double operator()(const Vec2& p) const;
  double area() const;

 private:
  std::array<Vec2, 3> p_{Vec2::Zero(), Vec2::Zero(), Vec2::Zero()};
  std::array<double, 6> v_{};
  double inv_det_ = 0;
};

}  // namespace penumbra

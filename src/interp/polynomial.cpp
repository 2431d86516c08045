#include "interp/polynomial.h"

#include <cmath>

namespace penumbra {
namespace {

// Second (true) barycentric formula on nodes x with weights w: the interpolant's value at t,
// or the node value exactly when t is a node.
double barycentric_1d(const std::vector<double>& x, const std::vector<double>& w, const double* f, size_t stride,
                      double t) {
  double num = 0, den = 0;
  for (size_t i = 0; i < x.size(); ++i) {
    const double d = t - x[i];
    if (d == 0) return f[i * stride];
    const double c = w[i] / d;
    num += c * f[i * stride];
    den += c;
  }
  return num / den;
}

}  // namespace

std::vector<double> TensorInterpolant::nodes(double a, double b, int n) {
  std::vector<double> x(size_t(n) + 1);
  for (int i = 0; i <= n; ++i) x[i] = 0.5 * (a + b) - 0.5 * (b - a) * std::cos(M_PI * i / n);
  x.front() = a;  // the ends exactly, so neighbouring domains share their corner nodes
  x.back() = b;
  return x;
}

TensorInterpolant::TensorInterpolant(const Rect2& domain, int degree, const std::function<double(const Vec2&)>& f)
    : domain_(domain), n_(degree) {
  xs_ = nodes(domain.lo.x(), domain.hi.x(), n_);
  ys_ = nodes(domain.lo.y(), domain.hi.y(), n_);
  // Chebyshev–Lobatto weights: (-1)^i, halved at both ends (Berrut & Trefethen, eq. 5.4).
  w_.resize(size_t(n_) + 1);
  for (int i = 0; i <= n_; ++i) w_[i] = ((i % 2) ? -1.0 : 1.0) * ((i == 0 || i == n_) ? 0.5 : 1.0);
  values_.resize(size_t(n_ + 1) * (n_ + 1));
  for (int j = 0; j <= n_; ++j)
    for (int i = 0; i <= n_; ++i) values_[size_t(j) * (n_ + 1) + i] = f(Vec2(xs_[i], ys_[j]));
}

double TensorInterpolant::operator()(const Vec2& p) const {
  // Interpolate each row in x, then the column of row values in y.
  double col[32];
  std::vector<double> heap;
  double* c = col;
  if (n_ + 1 > 32) heap.resize(size_t(n_) + 1), c = heap.data();
  for (int j = 0; j <= n_; ++j) c[j] = barycentric_1d(xs_, w_, &values_[size_t(j) * (n_ + 1)], 1, p.x());
  return barycentric_1d(ys_, w_, c, 1, p.y());
}

QuadraticTriangle::QuadraticTriangle(const Vec2& a, const Vec2& b, const Vec2& c,
                                     const std::function<double(const Vec2&)>& f)
    : p_{a, b, c} {
  const double det = (b - a).x() * (c - a).y() - (b - a).y() * (c - a).x();
  inv_det_ = det != 0 ? 1.0 / det : 0.0;
  for (int k = 0; k < 6; ++k) v_[k] = f(node(k));
}

Vec2 QuadraticTriangle::node(int k) const {
  if (k < 3) return p_[k];
  return 0.5 * (p_[k - 3] + p_[(k - 2) % 3]);
}

std::array<double, 3> QuadraticTriangle::barycentric(const Vec2& p) const {
  const Vec2 d = p - p_[0], e1 = p_[1] - p_[0], e2 = p_[2] - p_[0];
  const double l1 = (d.x() * e2.y() - d.y() * e2.x()) * inv_det_;
  const double l2 = (e1.x() * d.y() - e1.y() * d.x()) * inv_det_;
  return {1.0 - l1 - l2, l1, l2};
}

double QuadraticTriangle::operator()(const Vec2& p) const {
  const auto l = barycentric(p);
  // Quadratic Lagrange basis: corners l_i (2 l_i - 1), midpoints 4 l_i l_j.
  return v_[0] * l[0] * (2 * l[0] - 1) + v_[1] * l[1] * (2 * l[1] - 1) + v_[2] * l[2] * (2 * l[2] - 1) +
         4 * (v_[3] * l[0] * l[1] + v_[4] * l[1] * l[2] + v_[5] * l[2] * l[0]);
}

double QuadraticTriangle::area() const { return inv_det_ != 0 ? 0.5 / std::abs(inv_det_) : 0.0; }

}  // namespace penumbra

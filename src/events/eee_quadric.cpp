#include "events/eee_quadric.h"

#include <algorithm>
#include <cmath>

#include "geometry/predicates.h"

namespace penumbra {
namespace {

// Relative thresholds: two lines closer than this to parallel or to meeting have no proper
// quadric; a denominator this small against its terms is a point at infinity.
constexpr double kSkewTolerance = 1e-9;
constexpr double kInfinity = 1e-14;

// Real roots of c0 + c1 t + c2 t^2 (any degree up to 2), numerically stable form.
std::vector<double> quadratic_roots(double c0, double c1, double c2) {
  const double scale = std::max({std::abs(c0), std::abs(c1), std::abs(c2)});
  if (scale == 0) return {};
  if (std::abs(c2) <= 1e-14 * scale) {
    if (std::abs(c1) <= 1e-14 * scale) return {};
    return {-c0 / c1};
  }
  const double disc = c1 * c1 - 4 * c2 * c0;
  if (disc < 0) return {};
  const double q = -0.5 * (c1 + std::copysign(std::sqrt(disc), c1));
  std::vector<double> r{q / c2};
  if (q != 0) r.push_back(c0 / q);
  return r;
}

// Crossing-number test of a 2-D point against a simple polygon (either orientation).
bool inside_outline(const Vec2& p, const std::vector<Vec2>& outline) {
  return point_in_polygon(outline, p) == PolygonSide::Inside;
}

}  // namespace

std::optional<double> EeeQuadric::Moebius::operator()(double t) const {
  const double den = den0 + den1 * t;
  if (std::abs(den) <= kInfinity * (std::abs(den0) + std::abs(den1 * t))) return std::nullopt;
  return (num0 + num1 * t) / den;
}

std::optional<EeeQuadric> EeeQuadric::of(const Segment3& e1, const Segment3& e2, const Segment3& e3) {
  EeeQuadric q;
  q.e_ = {e1, e2, e3};
  q.origin_ = (e1.a + e1.b + e2.a + e2.b + e3.a + e3.b) / 6.0;
  double size = 0;
  for (int i = 0; i < 3; ++i) {
    q.p_[i] = q.e_[i].a - q.origin_;
    q.d_[i] = q.e_[i].b - q.e_[i].a;
    const double len = q.d_[i].norm();
    if (!(len > 0) || !std::isfinite(len)) return std::nullopt;
    size = std::max({size, (q.e_[i].a - q.origin_).norm(), (q.e_[i].b - q.origin_).norm()});
  }
  // Pairwise skew: not parallel, and the common perpendicular not (nearly) of zero length.
  for (int i = 0; i < 3; ++i)
    for (int j = i + 1; j < 3; ++j) {
      const Vec3 c = q.d_[i].cross(q.d_[j]);
      const double cn = c.norm();
      if (cn <= kSkewTolerance * q.d_[i].norm() * q.d_[j].norm()) return std::nullopt;
      if (std::abs((q.p_[j] - q.p_[i]).dot(c)) <= kSkewTolerance * cn * size) return std::nullopt;
    }
  const auto& p = q.p_;
  const auto& d = q.d_;
  auto linear = [](const Vec3& w, const Vec3& through) { return Linear{w, w.dot(through)}; };
  q.f1_ = linear(d[0].cross(d[1]), p[1]);
  q.f2_ = linear((p[2] - p[0]).cross(d[2]), p[2]);
  q.f3_ = linear(d[0].cross(d[2]), p[2]);
  q.f4_ = linear((p[1] - p[0]).cross(d[1]), p[1]);
  // (w.Y - w0)(z.Y - z0) = Y^T (w z^T) Y - (w0 z + z0 w).Y + w0 z0, symmetrized.
  auto sym = [](const Vec3& a, const Vec3& b) -> Eigen::Matrix3d {
    return 0.5 * (a * b.transpose() + b * a.transpose());
  };
  q.m_ = sym(q.f1_.w, q.f2_.w) - sym(q.f3_.w, q.f4_.w);
  q.g_ = 0.5 * (-(q.f1_.w0 * q.f2_.w + q.f2_.w0 * q.f1_.w) + (q.f3_.w0 * q.f4_.w + q.f4_.w0 * q.f3_.w));
  q.k_ = q.f1_.w0 * q.f2_.w0 - q.f3_.w0 * q.f4_.w0;

  // s(t): the plane (Q(t), L3) meets L2 at p2 + s d2, s = m3.(Q - p2) / m3.d2 with
  // m3 = d3 x (Q - p3); both are linear in t (the t^2 term is a triple product with d1 twice).
  {
    const Vec3 w = p[0] - p[2], v = p[0] - p[1];
    const Vec3 a = d[2].cross(w), b = d[2].cross(d[0]);
    q.s_of_t_ = {a.dot(v), a.dot(d[0]) + b.dot(v), a.dot(d[1]), b.dot(d[1])};
  }
  // r(t): the same with e2 and e3 exchanged.
  {
    const Vec3 w = p[0] - p[1], v = p[0] - p[2];
    const Vec3 a = d[1].cross(w), b = d[1].cross(d[0]);
    q.r_of_t_ = {a.dot(v), a.dot(d[0]) + b.dot(v), a.dot(d[2]), b.dot(d[2])};
  }
  q.compute_valid_region();
  return q;
}

double EeeQuadric::eval(const Vec3& x) const {
  const Vec3 y = x - origin_;
  return f1_(y) * f2_(y) - f3_(y) * f4_(y);
}

double EeeQuadric::magnitude(const Vec3& x) const {
  const Vec3 y = x - origin_;
  return std::abs(f1_(y) * f2_(y)) + std::abs(f3_(y) * f4_(y));
}

std::array<double, 2> EeeQuadric::eval_with_magnitude(const Vec3& x) const {
  const Vec3 y = x - origin_;
  const double a = f1_(y) * f2_(y), b = f3_(y) * f4_(y);
  return {a - b, std::abs(a) + std::abs(b)};
}

std::array<double, 10> EeeQuadric::coefficients() const {
  // X = Y + o: Q = X^T M X + 2 (g - M o).X + (o^T M o - 2 g.o + k).
  const Vec3 lin = 2.0 * (g_ - m_ * origin_);
  const double c = origin_.dot(m_ * origin_) - 2.0 * g_.dot(origin_) + k_;
  return {m_(0, 0), m_(1, 1), m_(2, 2), 2 * m_(1, 2), 2 * m_(0, 2), 2 * m_(0, 1), lin.x(), lin.y(), lin.z(), c};
}

std::optional<double> EeeQuadric::first_edge_parameter(const Vec3& x) const {
  const Vec3 y = x - origin_;
  // Of the two planes through the ruling, use the one less parallel to e1 (on the quadric both
  // give the same t); a point on e2 or e3 leaves only the other plane, as §3.3.2 says.
  const Vec3 n2 = d_[1].cross(y - p_[1]), n3 = d_[2].cross(y - p_[2]);
  const double c2 = std::abs(n2.dot(d_[0])), c3 = std::abs(n3.dot(d_[0]));
  // A normal that is rounding noise (P on or next to that line) carries no plane.
  auto quality = [](double c, const Vec3& n, const Vec3& d, const Vec3& w) {
    const double nn = n.norm();
    return nn <= 1e-8 * d.norm() * w.norm() ? 0.0 : c / nn;
  };
  const double q2 = quality(c2, n2, d_[1], y - p_[1]), q3 = quality(c3, n3, d_[2], y - p_[2]);
  const Vec3& n = q2 >= q3 ? n2 : n3;
  const double den = n.dot(d_[0]);
  if (std::abs(den) <= kInfinity * n.norm() * d_[0].norm()) return std::nullopt;
  return n.dot(y - p_[0]) / den;
}

std::optional<Ruling> EeeQuadric::ruling(double t) const {
  const auto s = s_of_t_(t), r = r_of_t_(t);
  if (!s || !r) return std::nullopt;
  Ruling out;
  out.t = t;
  out.s = *s;
  out.r = *r;
  out.on_e1 = origin_ + p_[0] + t * d_[0];
  out.on_e2 = origin_ + p_[1] + *s * d_[1];
  out.on_e3 = origin_ + p_[2] + *r * d_[2];
  return out;
}

void EeeQuadric::compute_valid_region() {
  // Break [0, 1] where s or r reaches 0 or 1 or passes through infinity (each a linear equation
  // in t); between breaks both are continuous, so one sample decides each piece.
  std::vector<double> cuts{0.0, 1.0};
  auto add_root = [&](double c0, double c1) {
    if (c1 != 0) {
      const double t = -c0 / c1;
      if (t > 0 && t < 1) cuts.push_back(t);
    }
  };
  for (const Moebius* m : {&s_of_t_, &r_of_t_}) {
    add_root(m->num0, m->num1);                      // parameter 0
    add_root(m->num0 - m->den0, m->num1 - m->den1);  // parameter 1
    add_root(m->den0, m->den1);                      // at infinity
  }
  std::sort(cuts.begin(), cuts.end());
  cuts.erase(std::unique(cuts.begin(), cuts.end()), cuts.end());
  valid_.clear();
  for (size_t i = 0; i + 1 < cuts.size(); ++i) {
    const double mid = 0.5 * (cuts[i] + cuts[i + 1]);
    const auto s = s_of_t_(mid), r = r_of_t_(mid);
    if (!(s && r && *s > 0 && *s < 1 && *r > 0 && *r < 1)) continue;
    if (!valid_.empty() && valid_.back().hi == cuts[i])
      valid_.back().hi = cuts[i + 1];
    else
      valid_.push_back({cuts[i], cuts[i + 1]});
  }
}

bool EeeQuadric::is_valid(double t) const {
  return std::any_of(valid_.begin(), valid_.end(), [t](const ParamInterval& v) { return t >= v.lo && t <= v.hi; });
}

Conic EeeQuadric::trace(const ReceiverFrame& f) const {
  const Vec3 c0 = f.origin - origin_;
  const Vec3 mu = m_ * f.u, mv = m_ * f.v, mc = m_ * c0;
  Conic q;
  q.a = f.u.dot(mu);
  q.b = 2 * f.u.dot(mv);
  q.c = f.v.dot(mv);
  q.d = 2 * (f.u.dot(mc) + g_.dot(f.u));
  q.e = 2 * (f.v.dot(mc) + g_.dot(f.v));
  q.f = c0.dot(mc) + 2 * g_.dot(c0) + k_;
  return q.normalized();
}

std::optional<Vec2> EeeQuadric::ruling_on_plane(double t, const ReceiverFrame& f) const {
  const Vec3 q = p_[0] + t * d_[0];
  // The ruling's direction: the line of the planes (Q, L2) and (Q, L3).
  const Vec3 dir = d_[1].cross(q - p_[1]).cross(d_[2].cross(q - p_[2]));
  const double den = f.normal.dot(dir);
  if (std::abs(den) <= kInfinity * dir.norm()) return std::nullopt;
  const Vec3 o = f.origin - origin_;
  const Vec3 hit = q + (f.normal.dot(o - q) / den) * dir;
  return Vec2(hit.dot(f.u) - o.dot(f.u), hit.dot(f.v) - o.dot(f.v));
}

bool EeeQuadric::valid_part_meets(const ReceiverFrame& f, const std::vector<Vec2>& outline) const {
  if (outline.size() < 3 || valid_.empty()) return false;
  // Pieces of t on which the ruling's point on the plane moves continuously without crossing
  // the outline: cut at rulings parallel to the plane (n.dir(t) is quadratic in t: fitted
  // through three values) and at the conic's crossings with the outline edges.
  auto n_dot_dir = [&](double t) {
    const Vec3 q = p_[0] + t * d_[0];
    return f.normal.dot(d_[1].cross(q - p_[1]).cross(d_[2].cross(q - p_[2])));
  };
  const double h0 = n_dot_dir(0), h1 = n_dot_dir(0.5), h2 = n_dot_dir(1);
  const double c2 = 2 * (h2 - 2 * h1 + h0), c1 = h2 - h0 - c2;
  std::vector<double> cuts = quadratic_roots(h0, c1, c2);
  const Conic conic = trace(f);
  for (size_t i = 0; i < outline.size(); ++i) {
    const Vec2 a = outline[i], ab = outline[(i + 1) % outline.size()] - a;
    // conic(a + l ab) as a quadratic in l.
    const double q0 = conic.eval(a), qh = conic.eval(a + 0.5 * ab), q1 = conic.eval(a + ab);
    const double l2 = 2 * (q1 - 2 * qh + q0), l1 = q1 - q0 - l2;
    for (double l : quadratic_roots(q0, l1, l2)) {
      if (l < 0 || l > 1) continue;
      if (const auto t = first_edge_parameter(f.to_3d(a + l * ab))) cuts.push_back(*t);
    }
  }
  for (const ParamInterval& v : valid_) {
    std::vector<double> ts{v.lo, v.hi};
    for (double t : cuts)
      if (t > v.lo && t < v.hi) ts.push_back(t);
    std::sort(ts.begin(), ts.end());
    for (size_t i = 0; i + 1 < ts.size(); ++i) {
      if (!(ts[i + 1] > ts[i])) continue;
      const auto p = ruling_on_plane(0.5 * (ts[i] + ts[i + 1]), f);
      if (p && inside_outline(*p, outline)) return true;
    }
  }
  return false;
}

}  // namespace penumbra

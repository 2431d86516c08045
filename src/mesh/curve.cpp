// Geometry of segments and x-monotone conic arcs (see curve.h, conic.h; paper §3.1, §3.3).
#include "mesh/curve.h"

#include <algorithm>
#include <array>
#include <cmath>

#include "geometry/predicates.h"
#include "mesh/conic_exact.h"

namespace penumbra {

namespace {

// ---- small polynomials (degree <= 4), coefficients low to high ----
using Poly = std::array<double, 5>;

double peval(const Poly& p, int deg, double x) {
  double r = 0;
  for (int i = deg; i >= 0; --i) r = r * x + p[i];
  return r;
}
Poly pderiv(const Poly& p, int deg) {
  Poly r{};
  for (int i = 1; i <= deg; ++i) r[i - 1] = i * p[i];
  return r;
}
// Degree after dropping negligible leading terms: a term is compared by its size over the
// x-range (|p_i| xm^i), not by its bare coefficient — coefficients of different degrees have
// different units, and at coordinates ~1e5 a bare comparison dropped x^4 terms that dominate
// (found by fuzz_mesh: a missed arc-arc crossing).
int pdegree(const Poly& p, int deg, double xm) {
  double scale = 0, w = 1;
  std::array<double, 5> size{};
  for (int i = 0; i <= deg; ++i, w *= xm) scale = std::max(scale, size[i] = std::abs(p[i]) * w);
  while (deg > 0 && size[deg] <= 1e-14 * scale) --deg;
  return deg;
}
// Real roots of p in [lo, hi] by isolation with the roots of p' (recursively), then bisection.
// Double roots (tangencies) show as extrema where |p| is tiny relative to the coefficients.
void proots(const Poly& p, int deg, double lo, double hi, std::vector<double>& out) {
  // The magnitude of x over [lo, hi]: terms are sized by it (an absolute 1 here made every
  // extremum of a conic smaller than ~1e-5 "touch zero": invented vertical tangents, found by
  // fuzz/fuzz_mesh at scale 1e-6).
  const double xm = std::max({std::abs(lo), std::abs(hi), hi - lo, 1e-300});
  deg = pdegree(p, deg, xm);
  if (deg <= 0) return;
  if (deg == 1) {
    const double x = -p[0] / p[1];
    if (x >= lo && x <= hi) out.push_back(x);
    return;
  }
  std::vector<double> crit;
  proots(pderiv(p, deg), deg - 1, lo, hi, crit);
  std::sort(crit.begin(), crit.end());
  double scale = 0;  // the size of p's terms over [lo, hi]
  for (int i = 0; i <= deg; ++i) scale += std::abs(p[i]) * std::pow(xm, i);
  std::vector<double> pts{lo};
  for (double c : crit) pts.push_back(c);
  pts.push_back(hi);
  for (size_t i = 0; i + 1 < pts.size(); ++i) {
    double a = pts[i], b = pts[i + 1];
    double fa = peval(p, deg, a), fb = peval(p, deg, b);
    if (fa == 0) {
      out.push_back(a);
      continue;
    }
    if ((fa < 0) != (fb < 0) && fb != 0) {
      for (int it = 0; it < 200 && b - a > 0; ++it) {
        const double m = 0.5 * (a + b);
        if (m <= a || m >= b) break;
        const double fm = peval(p, deg, m);
        if ((fm < 0) == (fa < 0)) {
          a = m;
          fa = fm;
        } else {
          b = m;
        }
      }
      out.push_back(0.5 * (a + b));
    }
  }
  if (peval(p, deg, hi) == 0) out.push_back(hi);
  for (double c : crit)  // tangency: extremum touching zero
    if (std::abs(peval(p, deg, c)) <= 1e-11 * scale) out.push_back(c);
}

Poly pmul(const Poly& a, int da, const Poly& b, int db) {
  Poly r{};
  for (int i = 0; i <= da; ++i)
    for (int j = 0; j <= db; ++j) r[i + j] += a[i] * b[j];
  return r;
}

const std::vector<std::pair<double, double>>& gauss_legendre() {
  // 20-point Gauss-Legendre on [0, 1], computed once by Newton on P_20 (immutable table).
  static const std::vector<std::pair<double, double>> table = [] {
    const int n = 20;
    std::vector<std::pair<double, double>> t;
    for (int i = 1; i <= n; ++i) {
      double x = std::cos(M_PI * (i - 0.25) / (n + 0.5)), dp = 0;
      for (int it = 0; it < 100; ++it) {
        double p0 = 1, p1 = x;
        for (int k = 2; k <= n; ++k) {
          const double p2 = ((2 * k - 1) * x * p1 - (k - 1) * p0) / k;
          p0 = p1;
          p1 = p2;
        }
        dp = n * (x * p1 - p0) / (x * x - 1);
        const double dx = p1 / dp;
        x -= dx;
        if (std::abs(dx) < 1e-16) break;
      }
      double p0 = 1, p1 = x;
      for (int k = 2; k <= n; ++k) {
        const double p2 = ((2 * k - 1) * x * p1 - (k - 1) * p0) / k;
        p0 = p1;
        p1 = p2;
      }
      dp = n * (x * p1 - p0) / (x * x - 1);
      t.push_back({0.5 * (x + 1), 1.0 / ((1 - x * x) * dp * dp)});
    }
    return t;
  }();
  return table;
}

}  // namespace

// ---------------------------------------------------------------- Conic
namespace {
// The magnitude of the coordinates two curves span (the size Conic::same_curve weighs by).
double coordinate_extent(const Curve& a, const Curve& b) {
  double m = 0;
  for (const Curve* c : {&a, &b}) {
    const Box2 bb = c->bbox();
    m = std::max({m, bb.lo.cwiseAbs().maxCoeff(), bb.hi.cwiseAbs().maxCoeff()});
  }
  return m;
}
}  // namespace

Conic Conic::normalized() const {
  const double m = std::max({std::abs(a), std::abs(b), std::abs(c), std::abs(d), std::abs(e), std::abs(f)});
  if (m == 0) return *this;
  return Conic{a / m, b / m, c / m, d / m, e / m, f / m};
}

bool Conic::same_curve(const Conic& o, double tol, double extent) const {
  const double s = extent > 0 && std::isfinite(extent) ? extent : 1.0;
  auto weighted = [s](const Conic& k) {
    std::array<double, 6> w{k.a * s * s, k.b * s * s, k.c * s * s, k.d * s, k.e * s, k.f};
    double m = 0;
    for (double v : w) m = std::max(m, std::abs(v));
    if (m > 0)
      for (double& v : w) v /= m;
    return w;
  };
  const std::array<double, 6> x = weighted(*this), y = weighted(o);
  bool same = true, opp = true;
  for (int i = 0; i < 6; ++i) {
    same = same && std::abs(x[i] - y[i]) <= tol;
    opp = opp && std::abs(x[i] + y[i]) <= tol;
  }
  return same || opp;
}

bool Conic::y_at(double x, int branch, double* y) const {
  const double bb = b * x + e, cc = (a * x + d) * x + f;
  if (c == 0) {
    if (bb == 0) return false;
    *y = -cc / bb;
    return true;
  }
  const double disc = std::max(0.0, bb * bb - 4 * c * cc);
  const double sq = std::sqrt(disc);
  const double sb = bb >= 0 ? 1.0 : -1.0;
  const double qq = -0.5 * (bb + sb * sq);
  if (branch * sb < 0) {
    *y = qq / c;
  } else {
    *y = qq != 0 ? cc / qq : -bb / (2 * c);
  }
  return std::isfinite(*y);
}

Conic Conic::ellipse(const Vec2& center, double rx, double ry, double angle) {
  // Axis-aligned x^2/rx^2 + y^2/ry^2 - 1 = 0, then rotated and translated.
  Conic q{1.0 / (rx * rx), 0, 1.0 / (ry * ry), 0, 0, -1};
  return q.transformed(angle, center);
}

Conic Conic::transformed(double angle, const Vec2& t) const {
  // Points p' = R p + t  <=>  p = R^T (p' - t). Substitute into the quadratic form.
  const double cs = std::cos(angle), sn = std::sin(angle);
  Eigen::Matrix3d M;  // homogeneous symmetric matrix of this conic
  M << a, b / 2, d / 2, b / 2, c, e / 2, d / 2, e / 2, f;
  Eigen::Matrix3d Tinv;  // maps p' -> p
  Tinv << cs, sn, -(cs * t.x() + sn * t.y()), -sn, cs, -(-sn * t.x() + cs * t.y()), 0, 0, 1;
  const Eigen::Matrix3d N = Tinv.transpose() * M * Tinv;
  return Conic{N(0, 0), 2 * N(0, 1), N(1, 1), 2 * N(0, 2), 2 * N(1, 2), N(2, 2)};
}

std::vector<Curve> x_monotone_arcs(const Conic& q0, const Vec2& lo, const Vec2& hi) {
  const Conic q = q0.normalized();
  std::vector<double> xs{lo.x(), hi.x()}, vt;
  // Vertical tangents: roots of the discriminant in x (a quadratic).
  {
    Poly dp{q.e * q.e - 4 * q.c * q.f, 2 * q.b * q.e - 4 * q.c * q.d, q.b * q.b - 4 * q.c * q.a, 0, 0};
    proots(dp, 2, lo.x(), hi.x(), vt);
    xs.insert(xs.end(), vt.begin(), vt.end());
  }
  if (q.c == 0 && q.b != 0) xs.push_back(-q.e / q.b);  // vertical asymptote
  // Where the conic crosses the box's horizontal sides.
  for (double y : {lo.y(), hi.y()}) {
    Poly hp{q.c * y * y + q.e * y + q.f, q.b * y + q.d, q.a, 0, 0};
    std::vector<double> r;
    proots(hp, 2, lo.x(), hi.x(), r);
    xs.insert(xs.end(), r.begin(), r.end());
  }
  std::sort(xs.begin(), xs.end());
  xs.erase(std::unique(xs.begin(), xs.end()), xs.end());
  std::vector<Curve> out;
  const double w = hi.x() - lo.x();
  for (size_t i = 0; i + 1 < xs.size(); ++i) {
    const double x0 = xs[i], x1 = xs[i + 1];
    if (x0 < lo.x() || x1 > hi.x() || x1 - x0 <= 1e-12 * w) continue;
    const double xm = 0.5 * (x0 + x1);
    if (q.discriminant_at(xm) <= 0 && q.c != 0) continue;
    for (int br : {1, -1}) {
      if (q.c == 0 && br == -1) break;
      double ym, y0, y1;
      if (!q.y_at(xm, br, &ym) || !q.y_at(x0, br, &y0) || !q.y_at(x1, br, &y1)) continue;
      // At a vertical tangent both branches meet in the double root -(b x + e) / 2c; use it so
      // the two arcs share their end point exactly (the discriminant's rounding would otherwise
      // open a gap of order sqrt(ulp)).
      auto is_vt = [&](double x) { return std::find(vt.begin(), vt.end(), x) != vt.end(); };
      if (q.c != 0 && is_vt(x0)) y0 = -(q.b * x0 + q.e) / (2 * q.c);
      if (q.c != 0 && is_vt(x1)) y1 = -(q.b * x1 + q.e) / (2 * q.c);
      if (ym < lo.y() || ym > hi.y()) continue;
      out.push_back(Curve::arc(q, Vec2(x0, y0), Vec2(x1, y1), q.c == 0 ? 1 : br));
    }
  }
  return out;
}

std::vector<Curve> conic_arc_between(const Conic& q, const Vec2& p0, const Vec2& p1, const Vec2& through,
                                     const Vec2& lo, const Vec2& hi, double tol) {
  const std::vector<Curve> arcs = x_monotone_arcs(q, lo, hi);
  const double L = (hi - lo).norm(), t = tol * L;
  auto find = [&](const Vec2& p, double* u) {
    int best = -1;
    double bd = t;
    for (int i = 0; i < int(arcs.size()); ++i) {
      double uu;
      const double d = arcs[i].distance(p, &uu);
      if (d <= bd) {
        bd = d;
        best = i;
        *u = uu;
      }
    }
    return best;
  };
  double u0 = 0, u1 = 0, um = 0;
  const int a0 = find(p0, &u0), a1 = find(p1, &u1), am = find(through, &um);
  if (a0 < 0 || a1 < 0 || am < 0) return {};
  // Walk from p0 in both directions along the conic, arc to arc through shared end points.
  for (int dir : {1, -1}) {
    std::vector<Curve> out;
    bool seen_mid = false;
    int cur = a0;
    double ustart = u0;
    Vec2 start = p0;
    for (int steps = 0; steps <= int(arcs.size()); ++steps) {
      const Curve& c = arcs[cur];
      // Does the target lie ahead on this arc?
      const bool ahead1 = cur == a1 && (dir > 0 ? u1 > ustart : u1 < ustart);
      if (cur == am && (dir > 0 ? um >= ustart && (!ahead1 || um <= u1) : um <= ustart && (!ahead1 || um >= u1)))
        seen_mid = true;
      if (ahead1) {
        out.push_back(c.sub(start, p1));
        if (seen_mid) return out;
        break;
      }
      const Vec2 end = dir > 0 ? c.target() : c.source();
      if ((end - start).norm() > 0) out.push_back(c.sub(start, end));
      // The next arc continues at `end` (a vertical tangent): the other arc ending there.
      int nxt = -1;
      for (int i = 0; i < int(arcs.size()) && nxt < 0; ++i)
        if (i != cur && ((arcs[i].source() - end).norm() <= t || (arcs[i].target() - end).norm() <= t)) nxt = i;
      if (nxt < 0) break;  // leaves the box
      const bool at_src = (arcs[nxt].source() - end).norm() <= t;
      dir = at_src ? 1 : -1;
      cur = nxt;
      ustart = at_src ? 0.0 : 1.0;
      start = at_src ? arcs[nxt].source() : arcs[nxt].target();
    }
  }
  return {};
}

// ---------------------------------------------------------------- Curve
Curve Curve::segment(const Vec2& s, const Vec2& t) {
  Curve c;
  c.kind_ = Kind::Segment;
  c.s_ = s;
  c.t_ = t;
  return c;
}

Curve Curve::arc(const Conic& q, const Vec2& s, const Vec2& t, int branch) {
  Curve c;
  c.kind_ = Kind::Arc;
  c.q_ = q.normalized();
  c.s_ = s;
  c.t_ = t;
  c.branch_ = c.q_.c == 0 ? 1 : (branch >= 0 ? 1 : -1);
  return c;
}

Curve Curve::arc_through(const Conic& q0, const Vec2& s, const Vec2& t, const Vec2& hint) {
  const Conic q = q0.normalized();
  int best = 1;
  double bd = std::numeric_limits<double>::infinity();
  for (int br : {1, -1}) {
    double y;
    if (q.y_at(hint.x(), br, &y) && std::abs(y - hint.y()) < bd) {
      bd = std::abs(y - hint.y());
      best = br;
    }
  }
  return arc(q, s, t, best);
}

Curve Curve::reversed() const {
  Curve c = *this;
  std::swap(c.s_, c.t_);
  return c;
}

Curve Curve::sub(const Vec2& p0, const Vec2& p1) const {
  Curve c = *this;
  c.s_ = p0;
  c.t_ = p1;
  if (is_arc() && p0.x() == p1.x()) c.kind_ = Kind::Segment;  // degenerate sliver: keep it straight
  return c;
}

double Curve::y_at_x(double x) const {
  if (is_segment()) {
    const double dx = t_.x() - s_.x();
    if (dx == 0) return std::min(s_.y(), t_.y());
    if (x == s_.x()) return s_.y();
    if (x == t_.x()) return t_.y();
    return s_.y() + (x - s_.x()) / dx * (t_.y() - s_.y());
  }
  if (x == s_.x()) return s_.y();
  if (x == t_.x()) return t_.y();
  double y;
  if (!q_.y_at(x, branch_, &y)) return 0.5 * (s_.y() + t_.y());
  return y;
}

Vec2 Curve::point_at(double u) const {
  if (u <= 0) return s_;
  if (u >= 1) return t_;
  if (is_segment()) return s_ + u * (t_ - s_);
  const double x = s_.x() + u * (t_.x() - s_.x());
  return Vec2(x, y_at_x(x));
}

Vec2 Curve::tangent_out(bool at_source) const {
  const Vec2& p = at_source ? s_ : t_;
  const Vec2& o = at_source ? t_ : s_;
  if (is_segment()) return (o - p).normalized();
  const Vec2 g = q_.grad(p);
  Vec2 tg(-g.y(), g.x());
  if (tg.squaredNorm() == 0) return (o - p).normalized();
  tg.normalize();
  // Orient along the arc by the secant from the conic's point at p.x to a nearby point on it
  // (robust at vertical tangents, where the sign of the tiny x-component of the gradient's
  // normal is rounding noise). Not the chord from p itself: an end may be a vertex the arc was
  // snapped to, off the conic by up to the snap distance, and on a steep arc that offset,
  // seen at the same x, exceeds the rise over 1e-3 of the arc, so the chord pointed backwards
  // (an EEE arc 3e-8 long leaving a vertex downwards was linked in upwards, into the face on
  // the other side of the vertex's edges: builtin:office-10).
  const Vec2 m = point_at(at_source ? 1e-3 : 1 - 1e-3);
  double y0;
  const Vec2 p0 = q_.y_at(p.x(), branch_, &y0) ? Vec2(p.x(), y0) : p;
  if (tg.dot(m - p0) < 0) tg = -tg;
  // The arc is x-monotone, so its travel direction never points back in x: a computed tangent
  // that does is a vertical tangent seen through rounding (the end point of a conic far from
  // the frame's origin is only known to ~sqrt(ulp) there). Its x-component would otherwise
  // decide the half-plane in the angular order at the vertex (found by fuzz_mesh: a cycle
  // judged clockwise at a vertical-tangent vertex).
  const double travel = o.x() - p.x();
  if ((travel > 0 && tg.x() < 0) || (travel < 0 && tg.x() > 0)) tg = Vec2(0.0, tg.y() >= 0 ? 1.0 : -1.0);
  return tg;
}

double Curve::curvature_out(bool at_source) const {
  if (is_segment()) return 0.0;
  const Vec2& p = at_source ? s_ : t_;
  const Vec2 t = tangent_out(at_source), n(-t.y(), t.x());
  const Vec2 g = q_.grad(p);
  const double tht = 2 * q_.a * t.x() * t.x() + 2 * q_.b * t.x() * t.y() + 2 * q_.c * t.y() * t.y();
  const double gn = g.dot(n);
  if (gn == 0) return 0.0;
  return -tht / gn;
}

Box2 Curve::bbox() const {
  Box2 b;
  b.extend(s_);
  b.extend(t_);
  if (is_arc()) {
    // Interior extrema in y: dy/dx = 0 <=> dF/dx = 2a x + b y + d = 0 on the conic.
    const double x0 = xmin(), x1 = xmax();
    std::vector<double> xs;
    if (q_.b != 0) {
      // y = -(2a x + d)/b substituted in F -> quadratic in x.
      const double k1 = -2 * q_.a / q_.b, k0 = -q_.d / q_.b;  // y = k1 x + k0
      Poly p{q_.c * k0 * k0 + q_.e * k0 + q_.f, q_.b * k0 + 2 * q_.c * k1 * k0 + q_.d + q_.e * k1,
             q_.a + q_.b * k1 + q_.c * k1 * k1, 0, 0};
      proots(p, 2, x0, x1, xs);
    } else if (q_.a != 0) {
      const double x = -q_.d / (2 * q_.a);
      if (x > x0 && x < x1) xs.push_back(x);
    }
    for (double x : xs) b.extend(Vec2(x, y_at_x(x)));
    // A few samples guard against a missed extremum (cheap, conservative).
    for (int i = 1; i < 8; ++i) b.extend(point_at(i / 8.0));
    const double pad = 1e-9 * (b.diagonal() + 1e-300) + 1e-300;
    b = b.inflated(pad);
  }
  return b;
}

double Curve::distance(const Vec2& p, double* u) const {
  if (is_segment()) {
    const Vec2 d = t_ - s_;
    const double l2 = d.squaredNorm();
    double t = l2 > 0 ? (p - s_).dot(d) / l2 : 0.0;
    t = std::clamp(t, 0.0, 1.0);
    if (u) *u = t;
    return (p - (s_ + t * d)).norm();
  }
  double best = (p - s_).norm(), bu = 0;
  if ((p - t_).norm() < best) {
    best = (p - t_).norm();
    bu = 1;
  }
  Vec2 r = p;
  for (int it = 0; it < 6; ++it) {
    const Vec2 g = q_.grad(r);
    const double gg = g.squaredNorm();
    if (gg == 0) break;
    r -= q_.eval(r) / gg * g;
  }
  const double dx = t_.x() - s_.x();
  for (double x : {r.x(), p.x()}) {
    if (x > xmin() && x < xmax()) {
      const Vec2 c(x, y_at_x(x));
      const double dd = (p - c).norm();
      if (dd < best) {
        best = dd;
        bu = (x - s_.x()) / dx;
      }
    }
  }
  // The projection r itself, when it lies on the arc: near a vertical tangent y(x) multiplies
  // the rounding of r.x by the slope (an arc 1.1e-16 wide in x and 8e-9 high, its points only
  // at the 3 doubles of its x-range, was 4e-9 from its own chord: two edges between the same two
  // vertices within the snap distance of each other were not merged, found by fuzz_mesh).
  if (r.x() >= xmin() && r.x() <= xmax() && std::isfinite(r.y())) {
    const double dfdy = 2 * q_.c * r.y() + q_.b * r.x() + q_.e;
    const double tol = 1e-12 * (std::abs(2 * q_.c * r.y()) + std::abs(q_.b * r.x()) + std::abs(q_.e));
    const double dd = (p - r).norm(), gn = q_.grad(r).norm();
    // r is on the conic (Newton converged) to far below dd or to the rounding of its coordinates.
    const double off = gn > 0 ? std::abs(q_.eval(r)) / gn : std::numeric_limits<double>::infinity();
    const bool on = off <= std::max(1e-9 * dd, 64 * std::numeric_limits<double>::epsilon() * r.cwiseAbs().maxCoeff());
    if (on && (q_.c == 0 || branch_ * dfdy >= -tol) && dd < best) {
      best = dd;
      bu = dx != 0 ? (r.x() - s_.x()) / dx : 0.0;
    }
  }
  if (u) *u = bu;
  return best;
}

double Curve::integral_y_dx() const {
  if (is_segment()) return 0.5 * (s_.y() + t_.y()) * (t_.x() - s_.x());
  const double x0 = s_.x(), dx = t_.x() - s_.x();
  const auto& gl = gauss_legendre();
  // x = x0 + dx * S(w), S(w) = w^2 (3 - 2w): S' vanishes at both ends, smoothing sqrt behaviour.
  auto panel = [&](double w0, double w1) {
    double s = 0;
    for (const auto& [t, wt] : gl) {
      const double w = w0 + t * (w1 - w0);
      const double S = w * w * (3 - 2 * w), dS = 6 * w * (1 - w);
      s += wt * y_at_x(x0 + dx * S) * dS;
    }
    return s * (w1 - w0) * dx;
  };
  const double scale = std::abs(dx) * (std::abs(s_.y()) + std::abs(t_.y()) + (t_ - s_).norm()) + 1e-300;
  // A budget of panels bounds the work where y itself is noisy (a conic so thin that y_at_x has
  // lost most digits, e.g. aspect 1e-8): there no refinement converges, and without the budget
  // every area call would evaluate 2^14 panels (seconds per face, found by fuzz/fuzz_mesh).
  int budget = 512;
  auto adapt = [&](auto&& self, double w0, double w1, double whole, int depth) -> double {
    const double m = 0.5 * (w0 + w1);
    const double l = panel(w0, m), r = panel(m, w1);
    if (depth >= 14 || --budget <= 0 || std::abs(l + r - whole) <= 1e-15 * scale) return l + r;
    return self(self, w0, m, l, depth + 1) + self(self, m, w1, r, depth + 1);
  };
  return adapt(adapt, 0.0, 1.0, panel(0.0, 1.0), 0);
}

void Curve::xs_at_y(double y, std::vector<double>& out) const {
  if (is_segment()) {
    const double y0 = s_.y(), y1 = t_.y();
    if (y0 == y1) return;
    if ((y < std::min(y0, y1)) || (y > std::max(y0, y1))) return;
    out.push_back(s_.x() + (y - y0) / (y1 - y0) * (t_.x() - s_.x()));
    return;
  }
  Poly hp{q_.c * y * y + q_.e * y + q_.f, q_.b * y + q_.d, q_.a, 0, 0};
  std::vector<double> r;
  proots(hp, 2, xmin(), xmax(), r);
  for (double x : r) {
    double y1 = 0, y2 = 0;
    const bool ok1 = q_.y_at(x, branch_, &y1), ok2 = q_.c != 0 && q_.y_at(x, -branch_, &y2);
    if (!ok1) continue;
    if (ok2 && std::abs(y2 - y) < std::abs(y1 - y)) continue;  // belongs to the other branch
    out.push_back(x);
  }
}

bool Curve::same_support(const Curve& o) const {
  if (is_segment() != o.is_segment()) return false;
  if (is_segment()) return true;
  return q_.same_curve(o.q_, 1e-9, coordinate_extent(*this, o)) &&
         (q_.c == 0 || branch_ == o.branch_ ||
          // opposite-sign normalization flips the branch label
          std::signbit(q_.c) != std::signbit(o.q_.c));
}

void Curve::polyline(std::vector<Vec2>& out, int n, bool include_source) const {
  if (include_source) out.push_back(s_);
  if (is_arc())
    for (int i = 1; i < n; ++i) out.push_back(point_at(double(i) / n));
  out.push_back(t_);
}

double Curve::length_estimate() const {
  if (is_segment()) return (t_ - s_).norm();
  double l = 0;
  Vec2 p = s_;
  for (int i = 1; i <= 16; ++i) {
    const Vec2 q = point_at(i / 16.0);
    l += (q - p).norm();
    p = q;
  }
  return l;
}

// ---------------------------------------------------------------- intersections
namespace {

void seg_seg(const Curve& a, const Curve& b, std::vector<CurveHit>& out) {
  const Vec2 &p = a.source(), &q = a.target(), &r = b.source(), &s = b.target();
  const int o1 = orient2d(p, q, r), o2 = orient2d(p, q, s);
  if (o1 * o2 >= 0) return;
  const int o3 = orient2d(r, s, p), o4 = orient2d(r, s, q);
  if (o3 * o4 >= 0) return;
  // Proper crossing: construct in double, parameters from cross products.
  const Vec2 d1 = q - p, d2 = s - r;
  const double den = cross2(d1, d2);
  double ua = cross2(r - p, d2) / den, ub = cross2(r - p, d1) / den;
  ua = std::clamp(ua, 0.0, 1.0);
  ub = std::clamp(ub, 0.0, 1.0);
  // Take the point from the better-conditioned (shorter) parameterization.
  const Vec2 X = d1.squaredNorm() <= d2.squaredNorm() ? p + ua * d1 : r + ub * d2;
  out.push_back({ua, ub, X});
}

// Whether X lies on q's branch `branch` (the sign of dF/dy = 2c y + b x + e, see on_arc), to tol.
bool on_branch(const Conic& q, int branch, const Vec2& X, double slack) {
  if (q.c == 0) return true;
  const double dfdy = 2 * q.c * X.y() + q.b * X.x() + q.e;
  const double tol =
      2 * std::abs(q.c) * slack + 1e-12 * (std::abs(2 * q.c * X.y()) + std::abs(q.b * X.x()) + std::abs(q.e));
  return branch * dfdy >= -tol;
}

// Whether X, a point of c's conic, lies on the arc c: within its x-range (or within `slack` of
// an end) and on its branch. A point's branch is the sign of dF/dy = 2c y + b x + e (y_at's root y has
// 2c y + b x + e = branch * sqrt(disc)), well defined everywhere off a vertical tangent and zero
// on it; points within `slack` of the tangent in y count for both branches.
bool on_arc(const Curve& c, const Vec2& X, double slack) {
  // Beyond the x-range only within `slack` of the end point itself: near a vertical tangent a
  // slack in x is a far larger one in y (a point of the conic 2.5e-9 beyond an arc's end in x lay
  // 5e-5 from it, and a segment's crossing there was taken for the arc's: found by fuzz_mesh).
  if (X.x() < c.xmin() || X.x() > c.xmax()) {
    const bool fwd = c.source().x() <= c.target().x();
    const Vec2& end = (X.x() < c.xmin()) == fwd ? c.source() : c.target();
    if (!((X - end).norm() <= slack)) return false;
  }
  return on_branch(c.conic(), c.branch(), X, slack);
}

// The rounding of the y of q's branch at x, as y_at computes it: the large root qq / c or the
// small one C / qq, qq = -(B + sgn(B) sqrt(D)) / 2. The error of qq is that of B and of sqrt(D),
// whose discriminant's rounding the square root raises to ~sqrt(ulp) near a vertical tangent
// (D -> 0). The small root divides by qq, not by c: bounding it by the large root's error over
// |c| made a conic with c ~ 1e-17 (an EEE trace that is nearly a hyperbola with a horizontal
// asymptote) "all rounding", and its transversal crossing with another arc, with y1 - y2 ~ 3e-3
// on both sides, was dropped (builtin:office-3: "edge ends lie in different faces").
double y_rounding(const Conic& q, int branch, double x) {
  double y = 0;
  q.y_at(x, branch, &y);
  const double u = 4 * std::numeric_limits<double>::epsilon();
  const double B = q.b * x + q.e, C = (q.a * x + q.d) * x + q.f;
  const double dB = u * (std::abs(q.b * x) + std::abs(q.e)),
               dC = u * (std::abs(q.a * x * x) + std::abs(q.d * x) + std::abs(q.f));
  if (q.c == 0) return B != 0 ? (dC + std::abs(y) * dB) / std::abs(B) + u * std::abs(y) : 0.0;
  const double D = B * B - 4 * q.c * C;
  const double err = u * (B * B + 2 * std::abs(B) * (std::abs(q.b * x) + std::abs(q.e)) + 4 * std::abs(q.c) * dC / u);
  const double dq = 0.5 * (dB + std::sqrt(std::max(D, 0.0) + err) - std::sqrt(std::max(D - err, 0.0)));
  const double qq = 0.5 * (std::abs(B) + std::sqrt(std::max(D, 0.0)));
  const bool large = branch * (B >= 0 ? 1 : -1) < 0 || qq == 0;
  return (large ? dq / std::abs(q.c) : (dC + std::abs(y) * dq) / qq) + u * std::abs(y);
}

double arc_param(const Curve& c, const Vec2& X) {
  return std::clamp((X.x() - c.source().x()) / (c.target().x() - c.source().x()), 0.0, 1.0);
}

// Newton on {F1 = 0, F2 = 0} (or a line and a conic) from X, safeguarded: a step is kept only
// if it lowers the summed distance estimates |F|/|grad F|. Near a tangency the Jacobian is
// nearly singular and an unguarded step would throw the point far off both curves.
Vec2 polish(const Conic& q1, const Conic* q2, const Vec2& lp, const Vec2& ld, Vec2 X) {
  auto eval = [&](const Vec2& P, double& f1, Vec2& g1, double& f2, Vec2& g2) {
    f1 = q1.eval(P);
    g1 = q1.grad(P);
    if (q2) {
      f2 = q2->eval(P);
      g2 = q2->grad(P);
    } else {
      f2 = cross2(ld, P - lp);
      g2 = Vec2(-ld.y(), ld.x());
    }
    const double n1 = g1.norm(), n2 = g2.norm();
    return (n1 > 0 ? std::abs(f1) / n1 : std::abs(f1)) + (n2 > 0 ? std::abs(f2) / n2 : std::abs(f2));
  };
  double f1, f2;
  Vec2 g1, g2;
  double res = eval(X, f1, g1, f2, g2);
  for (int it = 0; it < 8 && res > 0; ++it) {
    const double det = g1.x() * g2.y() - g1.y() * g2.x();
    if (det == 0 || !std::isfinite(det)) break;
    const Vec2 dX((f1 * g2.y() - f2 * g1.y()) / det, (g1.x() * f2 - g2.x() * f1) / det);
    const Vec2 Y = X - dX;
    double h1, h2;
    Vec2 k1, k2;
    const double r = eval(Y, h1, k1, h2, k2);
    if (!(r < res)) break;
    X = Y;
    res = r;
    f1 = h1;
    f2 = h2;
    g1 = k1;
    g2 = k2;
  }
  return X;
}

void seg_arc(const Curve& s, const Curve& c, bool swapped, std::vector<CurveHit>& out) {
  const Conic& q = c.conic();
  const Vec2 p = s.source(), w = s.target() - s.source();
  const double al = q.a * w.x() * w.x() + q.b * w.x() * w.y() + q.c * w.y() * w.y();
  const double be = 2 * q.a * p.x() * w.x() + q.b * (p.x() * w.y() + p.y() * w.x()) + 2 * q.c * p.y() * w.y() +
                    q.d * w.x() + q.e * w.y();
  const double ga = q.eval(p);
  std::vector<double> lam;
  const double sc = std::abs(al) + std::abs(be) + std::abs(ga);
  if (std::abs(al) <= 1e-15 * sc) {
    if (be != 0) lam.push_back(-ga / be);
  } else {
    // Tangency tolerance: a discriminant within 1e-13 of its terms' size is a double root
    // (rounding alone would otherwise split a tangency into two crossings ~sqrt(ulp) apart,
    // enclosing a sliver face of area ~1e-25). Genuine crossings closer than ~3e-7 x the
    // segment's length therefore become one touching point.
    double disc = be * be - 4 * al * ga;
    if (std::abs(disc) <= 1e-13 * (be * be + std::abs(4 * al * ga))) disc = 0;
    if (disc >= 0) {
      const double sq = std::sqrt(disc);
      const double qq = -0.5 * (be + (be >= 0 ? sq : -sq));
      if (qq != 0) {
        lam.push_back(qq / al);
        lam.push_back(ga / qq);
      } else
        lam.push_back(-be / (2 * al));
    }
  }
  const double len = w.norm();
  for (double l : lam) {
    if (!std::isfinite(l) || l < -1e-9 || l > 1 + 1e-9) continue;
    Vec2 X = p + l * w;
    X = polish(q, nullptr, p, w, X);
    if (!on_arc(c, X, 1e-9 * (len + c.length_estimate()))) continue;
    const double ls = std::clamp(w.squaredNorm() > 0 ? (X - p).dot(w) / w.squaredNorm() : 0.0, 0.0, 1.0);
    const double uc = arc_param(c, X);
    if (swapped)
      out.push_back({uc, ls, X});
    else
      out.push_back({ls, uc, X});
  }
}

// The maximal x-interval on which c's branch is defined, around c's x-range: bounded by the
// conic's vertical tangents (roots of the discriminant in x) or its vertical asymptote, infinite
// where the branch is. A function of the conic and the branch's component only, so every piece
// of an arc has the same one.
std::pair<double, double> branch_domain(const Curve& c) {
  const Conic& q = c.conic();
  const double inf = std::numeric_limits<double>::infinity(), xm = 0.5 * (c.xmin() + c.xmax());
  std::array<double, 2> r{};
  int n = 0;
  if (q.c == 0) {
    if (q.b != 0) r[n++] = -q.e / q.b;
  } else {
    n = exact::vertical_tangents(q, r.data());
  }
  if (n == 2 && r[1] < r[0]) std::swap(r[0], r[1]);
  // The root intervals partition the line; the branch is defined on alternate ones. Take the
  // interval containing the arc's middle or, when rounding puts that just outside (a piece a
  // few ulps wide at a vertical tangent), the one nearest to it where the branch is defined.
  std::vector<std::pair<double, double>> iv;
  double prev = -inf;
  for (int i = 0; i <= n; ++i) {
    const double nx = i < n ? r[i] : inf;
    const double mid = std::isinf(prev) ? (std::isinf(nx) ? 0.0 : nx - 1 - std::abs(nx))
                                        : (std::isinf(nx) ? prev + 1 + std::abs(prev) : 0.5 * (prev + nx));
    // Exactly: where the discriminant is nearly a perfect square in x (b^2 - 4ac cancelling:
    // an ellipse close to a parabola), its rounding at a far midpoint chose the wrong
    // intervals, and an arc's domain became (-inf, -1.9e13) (its crossings were all dropped,
    // "edge ends lie in different faces", found by fuzz_mesh).
    if (q.c == 0 || exact::sign_discriminant_at(q, mid) >= 0) iv.push_back({prev, nx});
    prev = nx;
  }
  if (iv.empty()) return {c.xmin(), c.xmax()};
  std::pair<double, double> best = iv[0];
  double bd = inf;
  for (const auto& [a, b] : iv) {
    const double d = xm < a ? a - xm : (xm > b ? xm - b : 0.0);
    if (d < bd) bd = d, best = {a, b};
  }
  return best;
}

// The points where two arcs cross or touch are those of their supporting branches, computed over
// the branches' common domain within the frame — never over the arcs' own x-ranges — and then
// restricted to the arcs. So the pieces an arc is split into meet another curve at exactly the
// points the whole arc did: insertion (which intersects a new arc with existing pieces) and
// validate() (which intersects the pieces) see the same crossings, touching points and
// tangencies, however ill-conditioned they are. Where every decision depended on the arcs'
// extent (root search range, samples halfway to the range's ends, tolerances relative to the
// arcs' lengths), nearly coincident conics near a vertical tangent were split at one point on
// insertion and found crossing or touching elsewhere by validate() (found by fuzz_mesh: "edges
// cross", "edge ends lie in different faces"). Tolerances are relative to the frame's size.
void arc_arc(const Curve& c1, const Curve& c2, const CurveFrame& frame, std::vector<CurveHit>& out);

// The same hits whichever arc comes first: the pair is taken in a fixed order of its conics and
// branches (polishing and bisection are not symmetric in rounding), so inserting a onto b's
// pieces and validating b's pieces against a's find the same points.
void arc_arc_ordered(const Curve& c1, const Curve& c2, const CurveFrame& frame, std::vector<CurveHit>& out) {
  const Conic &p = c1.conic(), &q = c2.conic();
  const std::array<double, 7> k1{p.a, p.b, p.c, p.d, p.e, p.f, double(c1.branch())},
      k2{q.a, q.b, q.c, q.d, q.e, q.f, double(c2.branch())};
  if (!(k2 < k1)) return arc_arc(c1, c2, frame, out);
  const size_t first = out.size();
  arc_arc(c2, c1, frame, out);
  for (size_t i = first; i < out.size(); ++i) std::swap(out[i].ua, out[i].ub);
}

void arc_arc(const Curve& c1, const Curve& c2, const CurveFrame& frame, std::vector<CurveHit>& out) {
  const Conic &q1 = c1.conic(), &q2 = c2.conic();
  if (q1.same_curve(q2, 1e-9, frame.extent)) return;
  const double size = frame.size, slack = 1e-9 * size;
  const double lo = std::max(c1.xmin(), c2.xmin()), hi = std::min(c1.xmax(), c2.xmax());
  if (lo > hi + slack) return;
  const auto [d1lo, d1hi] = branch_domain(c1);
  const auto [d2lo, d2hi] = branch_domain(c2);
  // The branches' common domain (a margin of the snap size: arc ends rounded a hair beyond a
  // vertical tangent stay inside), clipped to the frame.
  const double X0 = std::max({d1lo, d2lo, frame.xlo}) - slack, X1 = std::min({d1hi, d2hi, frame.xhi}) + slack;
  if (!(X0 < X1)) return;
  // Resultant in y of F1 = c1 y^2 + b1(x) y + a1(x) and F2 likewise: a quartic in x.
  const Poly a1{q1.f, q1.d, q1.a, 0, 0}, b1{q1.e, q1.b, 0, 0, 0}, a2{q2.f, q2.d, q2.a, 0, 0}, b2{q2.e, q2.b, 0, 0, 0};
  Poly u{}, v{}, w{};
  for (int i = 0; i < 3; ++i) u[i] = q1.c * a2[i] - q2.c * a1[i];
  for (int i = 0; i < 2; ++i) v[i] = q1.c * b2[i] - q2.c * b1[i];
  const Poly w1 = pmul(b1, 1, a2, 2), w2 = pmul(b2, 1, a1, 2);
  for (int i = 0; i < 4; ++i) w[i] = w1[i] - w2[i];
  const Poly uu = pmul(u, 2, u, 2), vw = pmul(v, 1, w, 3);
  Poly R{};
  for (int i = 0; i < 5; ++i) R[i] = uu[i] - vw[i];
  // Both conics linear in y (c = 0: hyperbolas with a horizontal asymptote, as an EEE quadric
  // leaves them): the resultant of two quadratics in y vanishes identically there (its leading
  // coefficients are zero); the resultant of the two linear polynomials is w itself.
  int deg = 4;
  if (q1.c == 0 && q2.c == 0) R = w, deg = 3;
  std::vector<double> xs0, xs;
  proots(R, deg, X0, X1, xs0);
  std::sort(xs0.begin(), xs0.end());
  // The branches' y (y_at_x of an arc returns its stored end point at the end's x exactly: the
  // branch itself is what every piece shares).
  auto y1 = [&](double x) {
    double y;
    return q1.y_at(x, c1.branch(), &y) ? y : std::numeric_limits<double>::quiet_NaN();
  };
  auto y2 = [&](double x) {
    double y;
    return q2.y_at(x, c2.branch(), &y) ? y : std::numeric_limits<double>::quiet_NaN();
  };
  auto gap = [&](double x) { return y1(x) - y2(x); };
  // The near-tangent radius: touching points are kept where the branches meet to it.
  const double touch = 1e-7 * size;
  // A touching point is a double root of R, which proots finds as an extremum of R within 1e-11
  // of R's terms. Where the conics nearly coincide R's coefficients cancel, the extremum's value
  // is mostly rounding, and the touching point was missed: the arcs were left touching unsplit
  // (fuzz_mesh: two circles 1e-5 apart touching near their vertical tangents, under the clang
  // build). So an extremum of R with no root of R up to its neighbouring extrema (R is monotone
  // there) where the branches meet to the near-tangent radius (docs/ARCHITECTURE.md, mesh/
  // robustness policy) is that touching point, judged on the branches' own distance rather than
  // on R's value.
  std::vector<double> crit;  // R's extrema
  proots(pderiv(R, deg), deg - 1, X0, X1, crit);
  std::sort(crit.begin(), crit.end());
  {
    const size_t roots = xs0.size();
    for (size_t k = 0; k < crit.size(); ++k) {
      const double x = crit[k], xl = k ? crit[k - 1] : X0, xr = k + 1 < crit.size() ? crit[k + 1] : X1;
      bool root_near = false;
      for (size_t i = 0; i < roots; ++i) root_near = root_near || (xs0[i] >= xl && xs0[i] <= xr);
      if (!root_near && x > X0 && x < X1 && std::abs(gap(x)) <= touch) xs0.push_back(x);
    }
    std::sort(xs0.begin(), xs0.end());
  }
  // Roots closer than the tangency tolerance are one double root (a tangency), as in seg_arc.
  const double tol_x = 3e-7 * size;
  for (size_t i = 0; i < xs0.size();) {
    size_t j = i + 1;
    while (j < xs0.size() && xs0[j] - xs0[j - 1] <= tol_x) ++j;
    xs.push_back(0.5 * (xs0[i] + xs0[j - 1]));
    i = j;
  }
  // The double roots of R decide the crossings only where they are well separated: from each
  // other, from the ends of the common domain (vertical tangents) and from near-double roots
  // (an extremum of R near zero). Where roots cluster, R's rounding moves them by more than
  // their distance, merged roots put a witness beyond a true root, and a pair of crossings of
  // one branch pair was lost (three nearly identical ellipses touching at their vertical
  // tangents: two crossings 4e-14 apart in x, 2e-10 in y, found by fuzz_mesh; "edge ends lie
  // in different faces"). There the roots are isolated exactly (exact::branch_roots: Sturm
  // sequences over the rationals the stored coefficients are), each with the exact sign of
  // y1 - y2 on either side.
  bool exact_roots = false;
  {
    // A root's uncertainty: a bound on R's rounding there (R computed from the same products
    // taken in absolute value, 16 units of rounding of that) over R's slope. A root closer than
    // that to another root or to an end of a branch's domain is not decided in double, nor is
    // an extremum of R within its rounding of zero (a pair of roots, or none).
    const bool end_lo = std::max(d1lo, d2lo) > frame.xlo, end_hi = std::min(d1hi, d2hi) < frame.xhi;
    const Poly dR = pderiv(R, deg);
    Poly Rabs{};
    {
      auto ab = [](const Poly& p) {
        Poly r;
        for (int i = 0; i < 5; ++i) r[i] = std::abs(p[i]);
        return r;
      };
      const Poly A1 = ab(a1), B1 = ab(b1), A2 = ab(a2), B2 = ab(b2);
      const double C1 = std::abs(q1.c), C2 = std::abs(q2.c);
      Poly U{}, V{}, W{};
      for (int i = 0; i < 3; ++i) U[i] = C1 * A2[i] + C2 * A1[i];
      for (int i = 0; i < 2; ++i) V[i] = C1 * B2[i] + C2 * B1[i];
      const Poly W1 = pmul(B1, 1, A2, 2), W2 = pmul(B2, 1, A1, 2);
      for (int i = 0; i < 4; ++i) W[i] = W1[i] + W2[i];
      const Poly UU = pmul(U, 2, U, 2), VW = pmul(V, 1, W, 3);
      for (int i = 0; i < 5; ++i) Rabs[i] = UU[i] + VW[i];
      if (q1.c == 0 && q2.c == 0) Rabs = W;
    }
    auto rounding = [&](double x) {
      return 16 * std::numeric_limits<double>::epsilon() * peval(Rabs, deg, std::abs(x));
    };
    // Only the roots deciding these arcs' hits matter: those near the arcs' common x-range and
    // their neighbours, whose samples lie in [span_lo, span_hi] (a root's decision is the same
    // for every piece of an arc: exact where it is uncertain, and the same in double where not).
    const double m = tol_x + slack;
    double span_lo = X0, span_hi = X1;
    for (double x : xs0) {
      if (x < lo - m) span_lo = x;
      if (x > hi + m && span_hi == X1) span_hi = x;
    }
    std::vector<double> ux(xs0.size());
    for (size_t i = 0; i < xs0.size(); ++i) ux[i] = rounding(xs0[i]) / std::abs(peval(dR, deg - 1, xs0[i]));
    for (size_t i = 0; i < xs0.size() && !exact_roots; ++i) {
      const double x = xs0[i];
      if (x < span_lo || x > span_hi) continue;
      const double u = ux[i];
      exact_roots = !(u < std::numeric_limits<double>::infinity()) ||
                    (i > 0 && xs0[i] - xs0[i - 1] <= std::max(u, ux[i - 1])) ||
                    (i + 1 < xs0.size() && xs0[i + 1] - xs0[i] <= std::max(u, ux[i + 1])) ||
                    (end_lo && x - X0 <= u) || (end_hi && X1 - x <= u);
    }
    for (double x : crit)
      exact_roots = exact_roots || (x >= span_lo && x <= span_hi && std::abs(peval(R, deg, x)) <= rounding(x));
  }
  std::vector<exact::BranchRoot> ex;
  if (exact_roots && exact::branch_roots(q1, c1.branch(), q2, c2.branch(), X0, X1, xs0, ex)) {
    // The double candidates away from every exact root stay touching candidates (no sign
    // change: never crossings): branches that meet within the near-tangent radius touch there
    // whether or not they meet exactly (a circle and a concentric ellipse 1e-13 apart at their
    // tops; dropping that touching point left the two unsplit).
    const size_t n_exact = ex.size();
    for (double x : xs) {
      bool near_root = false;
      for (size_t i = 0; i < n_exact; ++i) near_root = near_root || std::abs(ex[i].x - x) <= tol_x;
      if (!near_root) ex.push_back({x, 0, 0});
    }
    std::sort(ex.begin(), ex.end(), [](const exact::BranchRoot& a, const exact::BranchRoot& b) { return a.x < b.x; });
    xs.clear();
    for (const exact::BranchRoot& r : ex) xs.push_back(r.x);
  } else {
    exact_roots = false;
  }
  // Whether the branches cross at a root is decided by the sign of y1 - y2 on either side of it:
  // every zero of y1 - y2 is a root of R, so the sign is constant between consecutive roots, and
  // a change of sign is a crossing however inexact the root. (The roots are only known to the
  // rounding of R's O(1) coefficients, which cancel to ~1e-12 near short arcs, and near a
  // vertical tangent y(x) multiplies an error in x by the slope: testing |y1 - y2| at the root
  // dropped real crossings, and the unsplit pieces ran across the edge — "edge ends lie in
  // different faces" on office-1.) A root without a change of sign is a touching point, kept
  // when the branches meet there to the near-tangent radius, or a root of other branches.
  auto sgn = [](double v) { return (v > 0) - (v < 0); };
  // A sample is a witness only where y1 - y2 exceeds the rounding of the two y: a sample 1e-18
  // from two arcs' shared vertical tangent (conics 8 sizes from the origin) saw rounding's sign
  // and made their touching there a crossing 4e-12 away (found by fuzz_mesh).
  auto witness = [&](double x) {
    const double g = gap(x);
    return std::abs(g) > y_rounding(q1, c1.branch(), x) + y_rounding(q2, c2.branch(), x) ? sgn(g) : 0;
  };
  // The vertical-tangent point of a branch at a finite end xe of its domain.
  auto vt_point = [](const Conic& q, double xe) { return Vec2(xe, q.c != 0 ? -(q.b * xe + q.e) / (2 * q.c) : 0.0); };
  const int n = int(xs.size());
  for (int k = 0; k < n; ++k) {
    const double x = xs[k], xc = std::clamp(x, X0, X1);
    // Samples strictly between neighbouring roots (the domain's ends are no witnesses: branches
    // meeting at a shared vertical tangent have y1 - y2 of rounding's sign there).
    const double left = 0.5 * ((k == 0 ? X0 : std::clamp(xs[k - 1], X0, X1)) + xc);
    const double right = 0.5 * (xc + (k + 1 == n ? X1 : std::clamp(xs[k + 1], X0, X1)));
    const bool inside = X0 < left && left < xc && xc < right && right < X1;
    const int sl = exact_roots ? ex[k].left : (inside ? witness(left) : 0);
    const int sr = exact_roots ? ex[k].right : (inside ? witness(right) : 0);
    bool crossing = sl != 0 && sr != 0 && sl != sr;
    // Only roots near the arcs' common x-range concern them (a root's point moves by less than
    // the tangency tolerance under polishing).
    if (xc < lo - tol_x - slack || xc > hi + tol_x + slack) continue;
    Vec2 X(xc, 0.5 * (y1(xc) + y2(xc)));
    bool at_vt = false;
    // A touching root at an end of the common domain where both branches have their vertical
    // tangent at one point (to the near-tangent radius) is that point: an error of 1e-10 in the
    // root's x puts y ~1e-5 away along both (a circle and an ellipse sharing their left vertical
    // tangent "crossed" 1.6e-5 below it, found by fuzz_mesh). So is an exact crossing there
    // within the snap distance in x: two ellipses whose vertical tangents are 7e-22 apart cross
    // 2.7e-13 above and below them, and kept apart, the pieces between them, an ulp wide in x,
    // became chords that crossed (found by fuzz_mesh).
    if (!crossing || exact_roots)
      for (const auto& [e1, e2] : {std::pair{d1lo, d2lo}, std::pair{d1hi, d2hi}}) {
        if (!std::isfinite(e1) || !std::isfinite(e2) || q1.c == 0 || q2.c == 0) continue;
        // (An exact crossing only within the snap distance in x, where the pieces to it would
        // be chords; farther, it is kept: two circles sharing a vertical tangent to 7.6e-8 cross
        // 3e-5 from it, 2.4e-9 away in x.)
        const double reach = crossing ? slack : tol_x;
        if (!(std::abs(xc - e1) <= reach && std::abs(xc - e2) <= reach)) continue;
        const Vec2 P1 = vt_point(q1, e1), P2 = vt_point(q2, e2);
        if ((P1 - P2).norm() <= touch) X = P1, at_vt = true, crossing = false;
      }
    if (!at_vt) {
      if (!crossing && !(std::abs(gap(xc)) <= touch)) continue;
      if (!(exact_roots && crossing)) X = polish(q1, &q2, X, X, X);
      if (crossing && (exact_roots || !(X.x() >= left && X.x() <= right && on_branch(q1, c1.branch(), X, 0.0) &&
                                        on_branch(q2, c2.branch(), X, 0.0)))) {
        // Newton left the bracket (or the branch): bisect the sign change, y from the flatter
        // arc. An exactly isolated root is known to a few ulps already: its x is kept.
        double a = exact_roots ? xc : left, b = exact_roots ? xc : right;
        for (int it = 0; it < 200 && !exact_roots; ++it) {
          const double m = 0.5 * (a + b);
          if (m <= a || m >= b) break;
          (sgn(gap(m)) == sl ? a : b) = m;
        }
        const double xm = 0.5 * (a + b);
        auto slope = [&](const Conic& q, double y) {
          const Vec2 g = q.grad(Vec2(xm, y));
          return std::abs(g.x()) / (std::abs(g.y()) + 1e-300);
        };
        const double ya = y1(xm), yb = y2(xm);
        X = Vec2(xm, slope(q1, ya) <= slope(q2, yb) ? ya : yb);
      }
      if (!crossing && (!on_branch(q1, c1.branch(), X, slack) || !on_branch(q2, c2.branch(), X, slack))) continue;
    }
    // Restricted to the arcs (beyond an arc's x-range only within the slack of its end point).
    if (!on_arc(c1, X, slack) || !on_arc(c2, X, slack)) continue;
    bool dup = false;
    for (const auto& h : out) dup = dup || (h.p - X).norm() <= tol_x;
    if (dup) continue;
    out.push_back({arc_param(c1, X), arc_param(c2, X), X});
  }
}

}  // namespace

int Curve::compare_y_at_x(double x, double y0) const {
  auto sgn = [](double v) { return (v > 0) - (v < 0); };
  const double y = y_at_x(x);
  if (is_segment() || x == s_.x() || x == t_.x()) return sgn(y - y0);
  if (std::abs(y - y0) > y_rounding(q_, branch_, x)) return sgn(y - y0);
  int s = 0;
  return exact::compare_branch_y(q_, branch_, x, y0, &s) ? s : sgn(y - y0);
}

int Curve::compare_y_at_x(const Curve& a, const Curve& b, double x) {
  auto sgn = [](double v) { return (v > 0) - (v < 0); };
  const double ya = a.y_at_x(x), yb = b.y_at_x(x);
  const bool end_a = x == a.s_.x() || x == a.t_.x(), end_b = x == b.s_.x() || x == b.t_.x();
  if (a.is_segment() || b.is_segment() || end_a || end_b) {
    if (a.is_arc() && !end_a) return a.compare_y_at_x(x, yb);
    if (b.is_arc() && !end_b) return -b.compare_y_at_x(x, ya);
    return sgn(ya - yb);
  }
  if (std::abs(ya - yb) > y_rounding(a.q_, a.branch_, x) + y_rounding(b.q_, b.branch_, x)) return sgn(ya - yb);
  int s = 0;
  return exact::compare_branch_y(a.q_, a.branch_, b.q_, b.branch_, x, &s) ? s : sgn(ya - yb);
}

CurveFrame CurveFrame::of(const Box2& box) {
  CurveFrame f;
  f.xlo = box.lo.x();
  f.xhi = box.hi.x();
  f.size = box.diagonal();
  f.extent = std::max(box.lo.cwiseAbs().maxCoeff(), box.hi.cwiseAbs().maxCoeff());
  return f;
}

void intersect(const Curve& a, const Curve& b, std::vector<CurveHit>& out) {
  Box2 box = a.bbox();
  box.extend(b.bbox().lo);
  box.extend(b.bbox().hi);
  intersect(a, b, CurveFrame::of(box), out);
}

void intersect(const Curve& a, const Curve& b, const CurveFrame& frame, std::vector<CurveHit>& out) {
  const size_t first = out.size();
  if (a.is_segment() && b.is_segment())
    seg_seg(a, b, out);
  else if (a.is_segment())
    seg_arc(a, b, false, out);
  else if (b.is_segment())
    seg_arc(b, a, true, out);
  else
    arc_arc_ordered(a, b, frame, out);
  auto dir = [](const Curve& c, const Vec2& X) -> Vec2 {
    if (c.is_segment()) return (c.target() - c.source()).normalized();
    const Vec2 g = c.conic().grad(X);
    return Vec2(-g.y(), g.x()).normalized();
  };
  for (size_t i = first; i < out.size(); ++i)
    out[i].tangent = !(a.is_segment() && b.is_segment()) && std::abs(cross2(dir(a, out[i].p), dir(b, out[i].p))) < 1e-3;
}

}  // namespace penumbra

// Exact conic predicates (see conic_exact.h): branch y comparisons at an x, the real roots of two
// conics' resultant with the signs of y1 - y2 beside them, the discriminant's sign at an x.
#include "mesh/conic_exact.h"

#include <gmpxx.h>

#include <algorithm>
#include <cmath>
#include <limits>


namespace penumbra::exact {

namespace {

using Q = mpq_class;
using Z = mpz_class;

int sgn(const Q& v) { return ::sgn(v); }
int sgn(const Z& v) { return ::sgn(v); }
bool is_zero(const Q& v) { return ::sgn(v) == 0; }

// alpha + beta sqrt(d), d >= 0.
struct Root2 {
  Q alpha, beta, d;
};

// sign(a + b sqrt(d)), d >= 0.
int sign_of(const Q& a, const Q& b, const Q& d) {
  const int sa = sgn(a), sb = is_zero(d) ? 0 : sgn(b);
  if (sb == 0) return sa;
  if (sa == 0 || sa == sb) return sb;
  // Opposite signs: the larger magnitude wins, a^2 against b^2 d.
  return sa * sgn(a * a - b * b * d);
}

// sign(r1 - r2): with P = alpha1 - alpha2, L = P + beta1 sqrt(d1) and R = beta2 sqrt(d2); where L
// and R have one sign s, L - R = (L^2 - R^2) / (L + R) has the sign s sign(L^2 - R^2), and
// L^2 - R^2 = (P^2 + beta1^2 d1 - beta2^2 d2) + 2 P beta1 sqrt(d1) is again of the form a + b sqrt(d).
int compare(const Root2& r1, const Root2& r2) {
  const Q P = r1.alpha - r2.alpha;
  const int sl = sign_of(P, r1.beta, r1.d), sr = is_zero(r2.d) ? 0 : sgn(r2.beta);
  if (sl != sr) return sl > sr ? 1 : -1;
  if (sl == 0) return 0;
  return sl * sign_of(P * P + r1.beta * r1.beta * r1.d - r2.beta * r2.beta * r2.d, 2 * P * r1.beta, r1.d);
}

// The y of q's branch br at X.
bool branch_y(const Conic& q, int br, const Q& X, Root2* r) {
  const Q B = Q(q.b) * X + Q(q.e), C = (Q(q.a) * X + Q(q.d)) * X + Q(q.f);
  if (q.c == 0) {
    if (is_zero(B)) return false;
    *r = {-C / B, Q(0), Q(0)};
    return true;
  }
  const Q c2 = 2 * Q(q.c), D = B * B - 2 * c2 * C;
  if (sgn(D) < 0) return false;
  *r = {-B / c2, Q(br >= 0 ? 1 : -1) / c2, D};
  return true;
}

// sign(y1 - y2) of the two branches at X; 0 where either has no point.
int branch_gap_sign(const Conic& q1, int br1, const Conic& q2, int br2, const Q& X, bool* defined) {
  Root2 r1, r2;
  *defined = branch_y(q1, br1, X, &r1) && branch_y(q2, br2, X, &r2);
  return *defined ? compare(r1, r2) : 0;
}

// ---- polynomials over the rationals (low to high, no trailing zeros) ----
using QPoly = std::vector<Q>;

void trim(QPoly& p) {
  while (!p.empty() && is_zero(p.back())) p.pop_back();
}
// A dyadic rational n / 2^e (e >= 0): the doubles, and every point bisection reaches from them.
// Root isolation evaluates polynomials at such points in integers (no gcd per operation, which
// made rational arithmetic 50 times slower).
struct Dyadic {
  Z n;
  unsigned long e = 0;
};
Dyadic dyadic(double x) {
  const Q q(x);
  return {q.get_num(), mpz_sizeinbase(q.get_den().get_mpz_t(), 2) - 1};
}
// a + (b - a) t / 2^k.
Dyadic lerp(const Dyadic& a, const Dyadic& b, long t, unsigned long k) {
  const unsigned long e = std::max(a.e, b.e);
  const Z an = a.n << (e - a.e), bn = b.n << (e - b.e);
  return {(an << k) + (bn - an) * t, e + k};
}
Dyadic mid(const Dyadic& a, const Dyadic& b) { return lerp(a, b, 1, 1); }
bool less(const Dyadic& a, const Dyadic& b) {
  const unsigned long e = std::max(a.e, b.e);
  return (a.n << (e - a.e)) < (b.n << (e - b.e));
}
Q rational(const Dyadic& x) {
  Q q(x.n, Z(1) << x.e);
  q.canonicalize();
  return q;
}
double to_double(const Dyadic& x) {
  long ex = 0;
  const double m = mpz_get_d_2exp(&ex, x.n.get_mpz_t());
  return std::ldexp(m, int(ex - long(x.e)));
}

// A polynomial with integer coefficients (a positive multiple of a rational one).
using ZPoly = std::vector<Z>;
ZPoly integral(const QPoly& p) {
  Z l(1);
  for (const Q& c : p) mpz_lcm(l.get_mpz_t(), l.get_mpz_t(), c.get_den().get_mpz_t());
  ZPoly r;
  for (const Q& c : p) r.push_back(c.get_num() * (l / c.get_den()));
  return r;
}
// sign p(n / 2^e) = sign sum c_i n^i 2^(e (d - i)), by Horner's rule in place, in integers
// allocated once at their final size (growing them step by step cost half the time).
int sign_at(const ZPoly& p, const Dyadic& x) {
  if (p.empty()) return 0;
  const size_t d = p.size() - 1;
  size_t cbits = 0;
  for (const Z& c : p) cbits = std::max(cbits, mpz_sizeinbase(c.get_mpz_t(), 2));
  const size_t bits = cbits + d * (mpz_sizeinbase(x.n.get_mpz_t(), 2) + x.e) + 64;
  mpz_t r, t;
  mpz_init2(r, bits);
  mpz_init2(t, bits);
  mpz_set(r, p.back().get_mpz_t());
  for (size_t i = d; i-- > 0;) {
    mpz_mul(r, r, x.n.get_mpz_t());
    mpz_mul_2exp(t, p[i].get_mpz_t(), x.e * (d - i));
    mpz_add(r, r, t);
  }
  const int s = mpz_sgn(r);
  mpz_clear(r);
  mpz_clear(t);
  return s;
}
ZPoly primitive(ZPoly p) {
  while (!p.empty() && p.back() == 0) p.pop_back();
  Z g(0);
  for (const Z& c : p) mpz_gcd(g.get_mpz_t(), g.get_mpz_t(), c.get_mpz_t());
  if (g > 1)
    for (Z& c : p) mpz_divexact(c.get_mpz_t(), c.get_mpz_t(), g.get_mpz_t());
  return p;
}
ZPoly zderiv(const ZPoly& p) {
  ZPoly r;
  for (size_t i = 1; i < p.size(); ++i) r.push_back(Z(long(i)) * p[i]);
  return r;
}
// -rem(a, b) times a positive integer: each elimination step multiplies by lc(b), so after k
// steps the pseudo-remainder is lc(b)^k rem(a, b); its sign is corrected by sign(lc(b))^k.
ZPoly neg_prem(ZPoly a, const ZPoly& b) {
  int k = 0;
  while (a.size() >= b.size() && !a.empty()) {
    const size_t sh = a.size() - b.size();
    const Z la = a.back();
    for (Z& c : a) c *= b.back();
    for (size_t i = 0; i < b.size(); ++i) a[sh + i] -= la * b[i];
    a.pop_back();
    while (!a.empty() && a.back() == 0) a.pop_back();
    ++k;
  }
  const bool flip = (sgn(b.back()) < 0) && (k % 2 == 1);
  if (!flip)
    for (Z& c : a) c = -c;
  return a;
}

// Sign changes of the Sturm sequence at x (zeros skipped).
int variations(const std::vector<ZPoly>& chain, const Dyadic& x) {
  int v = 0, last = 0;
  for (const ZPoly& p : chain) {
    const int s = sign_at(p, x);
    if (s == 0) continue;
    if (last != 0 && s != last) ++v;
    last = s;
  }
  return v;
}

}  // namespace

bool branch_roots(const Conic& q1, int br1, const Conic& q2, int br2, double x0, double x1,
                  const std::vector<double>& hints, std::vector<BranchRoot>& out) {
  out.clear();
  if (!(x0 < x1)) return true;
  // The resultant in y of c1 y^2 + b1(x) y + a1(x) and c2 y^2 + b2(x) y + a2(x), as curve.cpp
  // computes it in double: (c1 a2 - c2 a1)^2 - (c1 b2 - c2 b1)(b1 a2 - b2 a1).
  const QPoly a1{Q(q1.f), Q(q1.d), Q(q1.a)}, b1{Q(q1.e), Q(q1.b)}, a2{Q(q2.f), Q(q2.d), Q(q2.a)},
      b2{Q(q2.e), Q(q2.b)};
  const Q c1(q1.c), c2(q2.c);
  auto mul = [](const QPoly& a, const QPoly& b) {
    QPoly r(a.size() + b.size() - 1, Q(0));
    for (size_t i = 0; i < a.size(); ++i)
      for (size_t j = 0; j < b.size(); ++j) r[i + j] += a[i] * b[j];
    return r;
  };
  auto sub = [](QPoly a, const QPoly& b) {
    if (a.size() < b.size()) a.resize(b.size(), Q(0));
    for (size_t i = 0; i < b.size(); ++i) a[i] -= b[i];
    trim(a);
    return a;
  };
  auto scale = [](QPoly a, const Q& k) {
    for (Q& v : a) v *= k;
    return a;
  };
  const QPoly u = sub(scale(a2, c1), scale(a1, c2)), v = sub(scale(b2, c1), scale(b1, c2));
  const QPoly w = sub(mul(b1, a2), mul(b2, a1));
  QPoly R = u.empty() ? QPoly{} : mul(u, u);
  if (!v.empty() && !w.empty()) R = sub(R, mul(v, w));
  trim(R);
  // Both linear in y: the resultant of the two linear polynomials is w.
  if (is_zero(c1) && is_zero(c2)) R = w;
  if (R.empty()) return false;
  if (R.size() == 1) return true;  // a non-zero constant: no common point
  // A Sturm sequence of R itself, in integers: pseudo-remainders (sign corrected) divided by
  // their content. Rational remainders and a square-free part cost gcds of growing rationals at
  // every operation (a millisecond per pair); the variation count is the number of distinct
  // roots whether or not R is square-free.
  std::vector<ZPoly> zchain{primitive(integral(R))};
  zchain.push_back(primitive(zderiv(zchain[0])));
  while (zchain.back().size() > 1) {
    ZPoly r = neg_prem(zchain[zchain.size() - 2], zchain.back());
    if (r.empty()) break;
    zchain.push_back(primitive(std::move(r)));
  }
  const ZPoly& zS = zchain[0];
  const double resolution = 0x1p-60 * std::max(std::abs(x0), std::abs(x1));
  // Ends that are no roots of S (nudged outwards; the range is a margin around the branches').
  Dyadic A = dyadic(x0), B = dyadic(x1);
  for (unsigned long k = 10; sign_at(zS, A) == 0; ++k) A = lerp(A, B, -1, k);
  for (unsigned long k = 10; sign_at(zS, B) == 0; ++k) B = lerp(B, A, -1, k);
  // Isolation by bisection on the Sturm count.
  struct Iv {
    Dyadic lo, hi;
  };
  std::vector<Iv> ivs;
  std::vector<std::pair<Iv, int>> todo{{{A, B}, variations(zchain, A) - variations(zchain, B)}};
  while (!todo.empty()) {
    auto [iv, n] = todo.back();
    todo.pop_back();
    if (n == 0) continue;
    if (n == 1) {
      ivs.push_back(iv);
      continue;
    }
    Dyadic m = mid(iv.lo, iv.hi);
    for (unsigned long k = 3; sign_at(zS, m) == 0; ++k) m = lerp(iv.lo, iv.hi, (1L << (k - 1)) + 1, k);
    const int nl = variations(zchain, iv.lo) - variations(zchain, m);
    todo.push_back({{m, iv.hi}, n - nl});
    todo.push_back({{iv.lo, m}, nl});
  }
  std::sort(ivs.begin(), ivs.end(), [](const Iv& a, const Iv& b) { return less(a.lo, b.lo); });
  // Refinement to a few ulps (of the range's coordinates near 0): by the sign of R where it changes across the root (odd
  // multiplicity), else by the Sturm count.
  for (Iv& iv : ivs) {
    const int sl = sign_at(zS, iv.lo), odd = sl != sign_at(zS, iv.hi);
    // A double estimate of the root inside the interval brackets it in a few evaluations: R
    // changes sign between h - delta and h + delta (odd multiplicity) or the Sturm count there is
    // one root (even), delta growing from a few ulps.
    for (double h : hints) {
      if (!less(iv.lo, dyadic(h)) || !less(dyadic(h), iv.hi)) continue;
      double delta = std::max(4 * (std::nextafter(std::abs(h), INFINITY) - std::abs(h)), resolution);
      for (int it = 0; it < 8; ++it, delta *= 256) {
        Dyadic a = dyadic(h - delta), b = dyadic(h + delta);
        if (less(a, iv.lo)) a = iv.lo;
        if (less(iv.hi, b)) b = iv.hi;
        const int sa = sign_at(zS, a), sb = sign_at(zS, b);
        if (odd ? (sa == sl && sb == -sl)
                : (sa != 0 && sb != 0 && variations(zchain, a) - variations(zchain, b) == 1)) {
          iv = {a, b};
          break;
        }
      }
      break;
    }
    int vl = odd ? 0 : variations(zchain, iv.lo);
    for (int it = 0; it < 200; ++it) {
      const double dl = to_double(iv.lo), dh = to_double(iv.hi);
      if (std::nextafter(std::nextafter(dl, dh), dh) >= dh || dh - dl <= resolution) break;
      const Dyadic m = mid(iv.lo, iv.hi);
      const int sm = sign_at(zS, m);
      if (sm == 0) {
        iv.lo = iv.hi = m;
        break;
      }
      if (odd) {
        (sm == sl ? iv.lo : iv.hi) = m;
      } else {
        const int vm = variations(zchain, m);
        if (vm == vl) {
          iv.lo = m;  // no root in (lo, m]
        } else {
          iv.hi = m;
        }
      }
    }
  }
  // The sign of y1 - y2 beside each root: at the middle of the gap to its neighbour or to the
  // range's end, moved towards the root while a branch has no point there (the gap then holds
  // a vertical tangent, beyond which that branch does not continue).
  // The sample is the double nearest the middle when that lies strictly inside the gap (short
  // numbers: cheaper rational arithmetic), else the middle itself.
  auto side = [&](const Dyadic& from, const Dyadic& towards) {
    Dyadic s = mid(from, towards);
    for (int it = 0; it < 80; ++it) {
      const Dyadic sd = dyadic(to_double(s));
      const bool inside = less(from, towards) ? less(from, sd) && less(sd, towards) : less(towards, sd) && less(sd, from);
      bool defined;
      const int sg = branch_gap_sign(q1, br1, q2, br2, rational(inside ? sd : s), &defined);
      if (defined) return sg;
      s = mid(s, towards);
    }
    return 0;
  };
  for (size_t k = 0; k < ivs.size(); ++k) {
    BranchRoot r;
    r.x = to_double(mid(ivs[k].lo, ivs[k].hi));
    r.left = side(k ? ivs[k - 1].hi : A, ivs[k].lo);
    r.right = side(k + 1 < ivs.size() ? ivs[k + 1].lo : B, ivs[k].hi);
    out.push_back(r);
  }
  return true;
}

bool compare_branch_y(const Conic& q1, int br1, const Conic& q2, int br2, double x, int* sign) {
  bool defined;
  const int s = branch_gap_sign(q1, br1, q2, br2, Q(x), &defined);
  if (defined) *sign = s;
  return defined;
}

bool compare_branch_y(const Conic& q, int br, double x, double y0, int* sign) {
  Root2 r;
  if (!branch_y(q, br, Q(x), &r)) return false;
  *sign = compare(r, Root2{Q(y0), Q(0), Q(0)});
  return true;
}

int sign_discriminant_at(const Conic& q, double x) {
  const double D = q.discriminant_at(x);
  const double B = std::abs(q.b * x) + std::abs(q.e), C = (std::abs(q.a * x) + std::abs(q.d)) * std::abs(x) + std::abs(q.f);
  const double err = 8 * std::numeric_limits<double>::epsilon() * (B * B + 4 * std::abs(q.c) * C);
  if (std::abs(D) > err) return D > 0 ? 1 : -1;
  const Q X(x), Bq = Q(q.b) * X + Q(q.e), Cq = (Q(q.a) * X + Q(q.d)) * X + Q(q.f);
  return sgn(Bq * Bq - 4 * Q(q.c) * Cq);
}

int vertical_tangents(const Conic& q, double* r) {
  if (q.c == 0) return 0;
  // D(x) = A x^2 + B x + C with A = b^2 - 4ca, B = 2be - 4cd, C = e^2 - 4cf.
  const double u = std::numeric_limits<double>::epsilon();
  const double A = q.b * q.b - 4 * q.c * q.a, B = 2 * q.b * q.e - 4 * q.c * q.d, C = q.e * q.e - 4 * q.c * q.f;
  const double eA = 4 * u * (q.b * q.b + std::abs(4 * q.c * q.a)), eB = 4 * u * (std::abs(2 * q.b * q.e) + std::abs(4 * q.c * q.d)),
               eC = 4 * u * (q.e * q.e + std::abs(4 * q.c * q.f));
  const double disc = B * B - 4 * A * C;
  const double edisc = 4 * u * (B * B + std::abs(4 * A * C)) + 2 * std::abs(B) * eB + eB * eB +
                       4 * (std::abs(A) * eC + std::abs(C) * eA + eA * eC);
  double a = A, b = B, c = C, dd = disc;
  int n;
  if (std::abs(A) > eA && std::abs(disc) > edisc) {
    n = disc > 0 ? 2 : 0;
  } else {
    const Q qa(q.a), qb(q.b), qc(q.c), qd(q.d), qe(q.e), qf(q.f);
    const Q xA = qb * qb - 4 * qc * qa, xB = 2 * qb * qe - 4 * qc * qd, xC = qe * qe - 4 * qc * qf;
    const Q xd = xB * xB - 4 * xA * xC;
    a = xA.get_d();
    b = xB.get_d();
    c = xC.get_d();
    dd = xd.get_d();
    if (is_zero(xA)) {
      if (is_zero(xB)) return 0;
      r[0] = Q(-xC / xB).get_d();
      return 1;
    }
    n = sgn(xd) > 0 ? 2 : (sgn(xd) == 0 ? 1 : 0);
    if (n == 1) {
      r[0] = r[1] = Q(-xB / (2 * xA)).get_d();
      return 2;
    }
  }
  if (n == 0) return 0;
  const double qq = -0.5 * (b + (b >= 0 ? 1.0 : -1.0) * std::sqrt(std::max(dd, 0.0)));
  r[0] = qq / a;
  r[1] = qq != 0 ? c / qq : r[0];
  if (r[1] < r[0]) std::swap(r[0], r[1]);
  return 2;
}

}  // namespace penumbra::exact

// The exact core of the explicit backprojection (see explicit.h for the method and its
// exactness argument). This is the one translation unit of penumbra that instantiates CGAL's
// exact Boolean operations; keep CGAL-heavy code here (it compiles slowly).
#include "backprojection/explicit.h"

#include <CGAL/Boolean_set_operations_2.h>
#include <CGAL/Exact_predicates_exact_constructions_kernel.h>
#include <CGAL/Polygon_2.h>
#include <CGAL/Polygon_set_2.h>
#include <CGAL/Polygon_with_holes_2.h>

#include <algorithm>
#include <cmath>
#include <optional>

#include "backprojection/explicit_filtered.h"
#include "geometry/polygon.h"

#if !defined(CGAL_HAS_THREADS)
#error "the explicit backprojection is called from TBB workers: it needs CGAL built with CGAL_HAS_THREADS"
#endif

namespace penumbra {

namespace {

using K = CGAL::Exact_predicates_exact_constructions_kernel;
using FT = K::FT;
// The exact number type under the lazy kernel (GMP rationals). The projection and clipping are
// computed directly in it: a lazy DAG per coordinate would pay one std::call_once (a futex
// syscall in glibc) per node the first time a degenerate predicate asks for exact values.
using Q = FT::ET;
CGAL::Sign sign_of(const Q& q) {
  const int s = sgn(q);
  return s > 0 ? CGAL::POSITIVE : (s < 0 ? CGAL::NEGATIVE : CGAL::ZERO);
}
using Point2 = K::Point_2;
using Segment2 = K::Segment_2;
using Polygon2 = CGAL::Polygon_2<K>;
using PolygonWH2 = CGAL::Polygon_with_holes_2<K>;
using PolygonSet2 = CGAL::Polygon_set_2<K>;

using Label = ExplicitLabel;

// Double filters of the exact signs below (clips, orientations, areas). mpq_get_d truncates, so a double approximation
// of an exact number q has |q_d - q| <= kU |q|, and kU also bounds the rounding of one double operation; each filter's
// bound covers both with a factor 2 to spare, plus an absolute term against underflow. A filter that cannot decide
// answers 0 and the exact sign is taken.
constexpr double kU = 0x1p-52;
constexpr double kTiny = 1e-290;

// A homogeneous point of the emitter plane's frame: (U/W, V/W) once W > 0.
// u, v, w are the doubles of U, V, W (for the filters).
struct HPoint {
  Q U, V, W;
  double u, v, w;
  HPoint(Q U_, Q V_, Q W_)
      : U(std::move(U_)), V(std::move(V_)), W(std::move(W_)), u(U.get_d()), v(V.get_d()), w(W.get_d()) {}
};

// Sign of a - b from approximations a, b within 1.5 kU of exact values (one product each): the
// double difference errs by <= 2 kU (|a| + |b|). 0 when undecided.
int filtered_difference(double a, double b) {
  const double d = a - b, err = 4 * kU * (std::abs(a) + std::abs(b)) + kTiny;
  return d > err ? 1 : (d < -err ? -1 : 0);
}

// Sutherland–Hodgman on a homogeneous polygon with per-edge labels (labels[k] is the label of
// the edge leaving vertex k): keeps f <= 0, decided by exact signs (the double filter fd first,
// 0 when undecided; exact values only where needed). New boundary pieces along f = 0 get `cut`.
template <class F, class FD>
void clip(std::vector<HPoint>& pts, std::vector<Label>& labels, F f, FD fd, Label cut) {
  const size_t n = pts.size();
  if (n == 0) return;
  std::vector<std::optional<Q>> s(n);
  std::vector<int> sg(n);
  bool any_out = false, any_in = false;
  for (size_t k = 0; k < n; ++k) {
    sg[k] = fd(pts[k]);
    if (sg[k] == 0) {
      s[k] = f(pts[k]);
      sg[k] = int(sign_of(*s[k]));
    }
    (sg[k] > 0 ? any_out : any_in) = true;
  }
  if (!any_out) return;
  std::vector<HPoint> op;
  std::vector<Label> ol;
  if (any_in) {
    auto value = [&](size_t k) -> const Q& {
      if (!s[k]) s[k] = f(pts[k]);
      return *s[k];
    };
    // The crossing pa + t (pb - pa), t = s_a / (s_a - s_b), times |s_a - s_b| > 0: a positive
    // multiple of it, with no division (the values stay dyadic, so GMP's gcds stay cheap).
    // Valid because later steps only use U/W, V/W and signs of clip functions linear in
    // (U, V, W) (see project_blocker).
    auto cross = [&](size_t a, size_t b) {
      const Q &sa = value(a), &sb = value(b);
      const HPoint& pa = pts[a];
      const HPoint& pb = pts[b];
      if (sg[a] > 0) return HPoint{sa * pb.U - sb * pa.U, sa * pb.V - sb * pa.V, sa * pb.W - sb * pa.W};
      return HPoint{sb * pa.U - sa * pb.U, sb * pa.V - sa * pb.V, sb * pa.W - sa * pb.W};
    };
    emit_clipped(pts, sg, labels, cut, cross, op, ol);
  }
  pts.swap(op);
  labels.swap(ol);
}

// Sign of (b - a) x (c - a) from approximations of relative error <= kU (0: undecided). With M
// the largest |coordinate|, each difference errs by <= 3 kU M, each product by <= 14 kU M^2, the
// result by <= 32 kU M^2.
int filtered_orientation(double ax, double ay, double bx, double by, double cx, double cy) {
  const double m = std::max({std::abs(ax), std::abs(ay), std::abs(bx), std::abs(by), std::abs(cx), std::abs(cy)});
  const double d = (bx - ax) * (cy - ay) - (by - ay) * (cx - ax);
  const double err = 64 * kU * m * m + kTiny;
  return d > err ? 1 : (d < -err ? -1 : 0);
}

// A projected blocker loop in exact rational frame coordinates, labels[k] on the edge k -> k+1;
// dx, dy are the doubles of x, y (for the filters).
struct QLoop {
  std::vector<Q> x, y;
  std::vector<double> dx, dy;
  std::vector<Label> labels;
  size_t size() const { return x.size(); }
  bool same(size_t i, const QLoop& o, size_t j) const { return x[i] == o.x[j] && y[i] == o.y[j]; }
  void push(Q px, Q py, Label l) {
    dx.push_back(px.get_d());
    dy.push_back(py.get_d());
    x.push_back(std::move(px));
    y.push_back(std::move(py));
    labels.push_back(l);
  }
  void push(const QLoop& o, size_t k, Label l) {
    x.push_back(o.x[k]);
    y.push_back(o.y[k]);
    dx.push_back(o.dx[k]);
    dy.push_back(o.dy[k]);
    labels.push_back(l);
  }
  void erase(size_t k) {
    x.erase(x.begin() + static_cast<long>(k));
    y.erase(y.begin() + static_cast<long>(k));
    dx.erase(dx.begin() + static_cast<long>(k));
    dy.erase(dy.begin() + static_cast<long>(k));
    labels.erase(labels.begin() + static_cast<long>(k));
  }
};

Q cross(const QLoop& L, size_t a, size_t b, size_t c) {
  return (L.x[b] - L.x[a]) * (L.y[c] - L.y[a]) - (L.y[b] - L.y[a]) * (L.x[c] - L.x[a]);
}
int cross_sign(const QLoop& L, size_t a, size_t b, size_t c) {
  const int f = filtered_orientation(L.dx[a], L.dy[a], L.dx[b], L.dy[b], L.dx[c], L.dy[c]);
  return f ? f : int(sign_of(cross(L, a, b, c)));
}

// Sign of twice the signed area. Filtered as the sum of the fan's orientations from vertex 0
// (the same number exactly): n - 2 terms of error <= 32 kU M^2 and size <= 8 M^2 each, summed
// with rounding <= n kU / 2 of their sizes.
int area_sign(const QLoop& L) {
  const size_t n = L.size();
  double m = 0, sum = 0;
  for (size_t k = 0; k < n; ++k) m = std::max({m, std::abs(L.dx[k]), std::abs(L.dy[k])});
  for (size_t k = 1; k + 1 < n; ++k)
    sum += (L.dx[k] - L.dx[0]) * (L.dy[k + 1] - L.dy[0]) - (L.dy[k] - L.dy[0]) * (L.dx[k + 1] - L.dx[0]);
  const double err = 2 * double(n) * (32 + 4 * double(n)) * kU * m * m + kTiny;
  if (sum > err) return 1;
  if (sum < -err) return -1;
  Q s = 0;
  for (size_t k = 0; k < n; ++k) s += L.x[k] * L.y[(k + 1) % n] - L.x[(k + 1) % n] * L.y[k];
  return int(sign_of(s));
}

// Counter-clockwise and convex (every turn left or straight, total turning one revolution):
// then simple, with no call into CGAL.
bool convex_ccw_exact(const QLoop& L) {
  const size_t n = L.size();
  double turning = 0;
  for (size_t k = 0; k < n; ++k) {
    const size_t k1 = (k + 1) % n, k2 = (k + 2) % n;
    if (cross_sign(L, k, k1, k2) < 0) return false;
    const double ax = Q(L.x[k1] - L.x[k]).get_d(), ay = Q(L.y[k1] - L.y[k]).get_d();
    const double bx = Q(L.x[k2] - L.x[k1]).get_d(), by = Q(L.y[k2] - L.y[k1]).get_d();
    turning += std::atan2(ax * by - ay * bx, ax * bx + ay * by);
  }
  return std::abs(turning - 2 * M_PI) < 1.0;
}
// The same decision, in doubles where every turn is certainly strictly left: each turn is then
// an angle in (0, pi), their sum a multiple of 2 pi known far better than the 1.0 allowed. A
// straight or reversing turn (where the doubles could give +pi or -pi) goes the exact way.
bool convex_ccw(const QLoop& L) {
  const size_t n = L.size();
  double turning = 0;
  for (size_t k = 0; k < n; ++k) {
    const size_t k1 = (k + 1) % n, k2 = (k + 2) % n;
    const int f = filtered_orientation(L.dx[k], L.dy[k], L.dx[k1], L.dy[k1], L.dx[k2], L.dy[k2]);
    if (f < 0) return false;
    if (f == 0) return convex_ccw_exact(L);
    const double ax = L.dx[k1] - L.dx[k], ay = L.dy[k1] - L.dy[k];
    const double bx = L.dx[k2] - L.dx[k1], by = L.dy[k2] - L.dy[k1];
    turning += std::atan2(ax * by - ay * bx, ax * bx + ay * by);
  }
  return std::abs(turning - 2 * M_PI) < 1.0;
}

Polygon2 to_polygon(const QLoop& L) {
  std::vector<Point2> pts;
  pts.reserve(L.size());
  for (size_t k = 0; k < L.size(); ++k) pts.emplace_back(FT(L.x[k]), FT(L.y[k]));
  return Polygon2(pts.begin(), pts.end());
}

// A counter-clockwise convex loop containing every point of `pts` (exact doubles; on its
// boundary counts): then it contains their convex hull.
bool convex_loop_contains(const QLoop& L, const std::vector<Vec2>& pts) {
  if (!convex_ccw(L)) return false;
  const size_t n = L.size();
  for (size_t k = 0; k < n; ++k) {
    const size_t k1 = (k + 1) % n;
    for (const Vec2& p : pts) {
      int f = filtered_orientation(L.dx[k], L.dy[k], L.dx[k1], L.dy[k1], p.x(), p.y());
      if (f == 0) {
        const Q px(p.x()), py(p.y());
        f = int(sign_of((L.x[k1] - L.x[k]) * (py - L.y[k]) - (L.y[k1] - L.y[k]) * (px - L.x[k])));
      }
      if (f < 0) return false;
    }
  }
  return true;
}

bool is_simple_loop(const QLoop& L) { return convex_ccw(L) || to_polygon(L).is_simple(); }

// Union of the projections of one object's faces by splicing along shared edges. Two loops
// (both counter-clockwise) that traverse a shared scene edge in opposite directions between
// identical points lie on opposite sides of it; splicing removes the edge, and spikes left
// where a third face closes a vertex are removed. As 1-chains the result is the sum of the
// faces' boundaries, so when it is a simple counter-clockwise loop the faces tile exactly the
// region it bounds (their winding numbers add up to its 0/1 winding number): the merged loop is
// exactly the union. A merged loop that is not simple is replaced by its faces again.
std::vector<QLoop> merge_object_loops(std::vector<QLoop> loops) {
  const size_t n0 = loops.size();
  if (n0 < 2) return loops;
  std::vector<std::vector<size_t>> members(n0);
  for (size_t k = 0; k < n0; ++k) members[k] = {k};
  const std::vector<QLoop> originals = loops;
  auto find_shared = [&](const QLoop& A, const QLoop& B, size_t& ea, size_t& eb) {
    for (size_t i = 0; i < A.size(); ++i) {
      if (A.labels[i].kind != Label::SceneEdge) continue;
      for (size_t j = 0; j < B.size(); ++j)
        if (B.labels[j].kind == Label::SceneEdge && B.labels[j].id == A.labels[i].id &&
            A.same(i, B, (j + 1) % B.size()) && A.same((i + 1) % A.size(), B, j)) {
          ea = i;
          eb = j;
          return true;
        }
    }
    return false;
  };
  for (bool merged = true; merged;) {
    merged = false;
    for (size_t i = 0; i < loops.size() && !merged; ++i)
      for (size_t j = i + 1; j < loops.size() && !merged; ++j) {
        size_t a, b;
        if (!find_shared(loops[i], loops[j], a, b)) continue;
        const QLoop &A = loops[i], &B = loops[j];
        const size_t na = A.size(), nb = B.size();
        QLoop M;
        // A from a+1 round to a (its edge a: u -> v is dropped), then B from b+2 round to b-1.
        for (size_t t = 1; t <= na; ++t) {
          const size_t k = (a + t) % na;
          M.push(A, k, k == a ? B.labels[(b + 1) % nb] : A.labels[k]);
        }
        for (size_t t = 2; t < nb; ++t) {
          const size_t k = (b + t) % nb;
          M.push(B, k, B.labels[k]);
        }
        // Remove spikes p -> c -> p.
        for (bool spiked = true; spiked && M.size() >= 3;) {
          spiked = false;
          const size_t m = M.size();
          for (size_t k = 0; k < m; ++k) {
            const size_t kp = (k + m - 1) % m, kn = (k + 1) % m;
            if (M.same(kp, M, kn)) {
              // ... p(kp) -> c(k) -> p(kn) -> y: keep p(kp) with the label of p(kn) -> y.
              M.labels[kp] = M.labels[kn];
              const size_t hi = std::max(k, kn), lo = std::min(k, kn);
              M.erase(hi);
              M.erase(lo);
              spiked = true;
              break;
            }
          }
        }
        std::vector<size_t> mem = members[i];
        mem.insert(mem.end(), members[j].begin(), members[j].end());
        loops.erase(loops.begin() + static_cast<long>(j));
        members.erase(members.begin() + static_cast<long>(j));
        if (M.size() < 3) {  // degenerate (cannot happen for faces of positive area)
          loops.erase(loops.begin() + static_cast<long>(i));
          members.erase(members.begin() + static_cast<long>(i));
          for (size_t k : mem) {
            loops.push_back(originals[k]);
            members.push_back({k});
          }
          return loops;  // give up merging this object
        }
        loops[i] = std::move(M);
        members[i] = std::move(mem);
        merged = true;
      }
  }
  std::vector<QLoop> out;
  for (size_t k = 0; k < loops.size(); ++k) {
    if (members[k].size() == 1 || (area_sign(loops[k]) > 0 && is_simple_loop(loops[k]))) {
      out.push_back(std::move(loops[k]));
    } else {
      for (size_t o : members[k]) out.push_back(originals[o]);
    }
  }
  return out;
}

struct Frame {
  DropAxisFrame axes;
  Q n[3];                     // emitter normal (the doubles, exactly)
  Q P[3];                     // the point
  Q dP;                       // height of P above the emitter plane (> 0)
  double bu0, bu1, bv0, bv1;  // box B strictly containing the emitter, in frame coordinates
  explicit Frame(const Vec3& normal) : axes(normal) {}
};

HPoint to_homogeneous(const Frame& fr, const Q (&x)[3]) {
  const Q w = fr.n[0] * (fr.P[0] - x[0]) + fr.n[1] * (fr.P[1] - x[1]) + fr.n[2] * (fr.P[2] - x[2]);
  const int i = fr.axes.i, j = fr.axes.j;
  return {fr.P[i] * w + (x[i] - fr.P[i]) * fr.dP, fr.P[j] * w + (x[j] - fr.P[j]) * fr.dP, w};
}

// Filter of project_blocker's clips: true when every vertex is certainly inside all five
// half-spaces (most blockers), where the clips change nothing. Each clip function is a - b with
// a, b approximated within 1.5 kU (one product), so its double errs by <= 2 kU (|a| + |b|).
bool certainly_unclipped(const Frame& fr, const std::vector<HPoint>& h) {
  const double dP = fr.dP.get_d();
  auto below = [](double a, double b) { return filtered_difference(a, b) < 0; };
  for (const HPoint& p : h)
    if (!below(p.w, dP) || !below(p.u, fr.bu1 * p.w) || !below(fr.bu0 * p.w, p.u) || !below(p.v, fr.bv1 * p.w) ||
        !below(fr.bv0 * p.w, p.v))
      return false;
  return true;
}

// Clips one blocker (homogeneous vertices, labels of its edges) to the part in front of the
// emitter plane and inside the cone over B, and projects it through P: a counter-clockwise loop
// of positive area, repeated points removed (not yet checked for simplicity). nullopt when
// nothing of positive area is left.
std::optional<QLoop> project_blocker(const Frame& fr, std::vector<HPoint> h, std::vector<Label> labels,
                                     PolygonId polygon) {
  // The first clip is affine in (U, V, W) and sees only the blocker's own vertices; its
  // crossings are positive multiples of the points (clip), as are the later clips' (all linear),
  // which leaves U/W, V/W and the signs of linear functions unchanged.
  if (!certainly_unclipped(fr, h)) {
    const Q& dP = fr.dP;
    const double dPd = dP.get_d();
    // In front of (or on) the emitter plane: h(x) >= 0  <=>  W <= d_P.
    clip(
        h, labels, [&](const HPoint& p) -> Q { return p.W - dP; },
        [&](const HPoint& p) { return filtered_difference(p.w, dPd); }, Label{Label::Trace, polygon});
    // The cone from P over B (W > 0 inside it, except at P itself).
    const Q bu0(fr.bu0), bu1(fr.bu1), bv0(fr.bv0), bv1(fr.bv1);
    const Label cone{Label::Cone, -1};
    clip(
        h, labels, [&](const HPoint& p) -> Q { return p.U - bu1 * p.W; },
        [&](const HPoint& p) { return filtered_difference(p.u, fr.bu1 * p.w); }, cone);
    clip(
        h, labels, [&](const HPoint& p) -> Q { return bu0 * p.W - p.U; },
        [&](const HPoint& p) { return filtered_difference(fr.bu0 * p.w, p.u); }, cone);
    clip(
        h, labels, [&](const HPoint& p) -> Q { return p.V - bv1 * p.W; },
        [&](const HPoint& p) { return filtered_difference(p.v, fr.bv1 * p.w); }, cone);
    clip(
        h, labels, [&](const HPoint& p) -> Q { return bv0 * p.W - p.V; },
        [&](const HPoint& p) { return filtered_difference(fr.bv0 * p.w, p.v); }, cone);
  }
  if (h.size() < 3) return std::nullopt;
  QLoop L;
  for (const HPoint& p : h) {
    if (sign_of(p.W) <= 0) return std::nullopt;  // contains P: degenerate, cannot block
    L.push(p.U / p.W, p.V / p.W, labels[L.size()]);
  }
  // Drop repeated points (zero-length edges).
  for (bool changed = true; changed && L.size() >= 3;) {
    changed = false;
    for (size_t k = 0; k < L.size(); ++k)
      if (L.same(k, L, (k + 1) % L.size())) {
        L.erase(k);
        changed = true;
        break;
      }
  }
  if (L.size() < 3) return std::nullopt;
  const int area = area_sign(L);
  if (area == 0) return std::nullopt;
  if (area < 0) {
    // Reverse: the edge from new vertex k to k+1 is the old edge from n-2-k to n-1-k.
    std::reverse(L.x.begin(), L.x.end());
    std::reverse(L.y.begin(), L.y.end());
    std::reverse(L.dx.begin(), L.dx.end());
    std::reverse(L.dy.begin(), L.dy.end());
    const size_t n = L.labels.size();
    std::vector<Label> rl(n);
    for (size_t k = 0; k < n; ++k) rl[k] = L.labels[(2 * n - 2 - k) % n];
    L.labels.swap(rl);
  }
  return L;
}

// The double-precision filter: may the projection of the polygon (vertices x) through P touch
// the emitter? Same clips as project_blocker, loosened (box B grown by 1e-6 of its size, the
// emitter-plane clip moved back by 1e-9 d_P), then a separating-axis test with margin against
// the emitter's bounding box, its edges (convex emitter) and the projection's own edges (when
// convex). False only when they are clearly apart.
bool may_touch_emitter(const std::vector<Vec3>& xs, const Vec3& P, const Vec3& n, double dP, const DropAxisFrame& ax,
                       const std::vector<Vec2>& ev, bool emitter_convex, double bu0, double bu1, double bv0,
                       double bv1) {
  struct H {
    double U, V, W;
  };
  std::vector<H> h, o;
  h.reserve(xs.size() + 5);
  const int i = ax.i, j = ax.j;
  for (const Vec3& x : xs) {
    const double w = n.dot(P - x);
    h.push_back({P[i] * w + (x[i] - P[i]) * dP, P[j] * w + (x[j] - P[j]) * dP, w});
  }
  const double size = std::max(bu1 - bu0, bv1 - bv0);
  const double grow = 1e-6 * size;
  bu0 -= grow;
  bu1 += grow;
  bv0 -= grow;
  bv1 += grow;
  auto clipd = [&](auto f) {
    o.clear();
    const size_t m = h.size();
    for (size_t a = 0; a < m; ++a) {
      const H& A = h[a];
      const H& B = h[(a + 1) % m];
      const double fa = f(A), fb = f(B);
      if (fa <= 0) o.push_back(A);
      if ((fa < 0 && fb > 0) || (fa > 0 && fb < 0)) {
        const double t = fa / (fa - fb);
        o.push_back({A.U + t * (B.U - A.U), A.V + t * (B.V - A.V), A.W + t * (B.W - A.W)});
      }
    }
    h.swap(o);
  };
  const double wmax = dP * (1 + 1e-9);
  clipd([&](const H& p) { return p.W - wmax; });
  clipd([&](const H& p) { return p.U - bu1 * p.W; });
  clipd([&](const H& p) { return bu0 * p.W - p.U; });
  clipd([&](const H& p) { return p.V - bv1 * p.W; });
  clipd([&](const H& p) { return bv0 * p.W - p.V; });
  if (h.size() < 3) return false;
  std::vector<Vec2> q;
  q.reserve(h.size());
  for (const H& p : h) {
    if (!(p.W > 0)) return true;  // let the exact path decide
    q.emplace_back(p.U / p.W, p.V / p.W);
  }
  const double eps = 1e-7 * size;
  // Boxes.
  double lo[2] = {INFINITY, INFINITY}, hi[2] = {-INFINITY, -INFINITY};
  double elo[2] = {INFINITY, INFINITY}, ehi[2] = {-INFINITY, -INFINITY};
  for (const Vec2& p : q)
    for (int k = 0; k < 2; ++k) {
      lo[k] = std::min(lo[k], p[k]);
      hi[k] = std::max(hi[k], p[k]);
    }
  for (const Vec2& p : ev)
    for (int k = 0; k < 2; ++k) {
      elo[k] = std::min(elo[k], p[k]);
      ehi[k] = std::max(ehi[k], p[k]);
    }
  for (int k = 0; k < 2; ++k)
    if (lo[k] > ehi[k] + eps || hi[k] < elo[k] - eps) return false;
  auto separated_by_edges = [&](const std::vector<Vec2>& poly, const std::vector<Vec2>& other) {
    // poly convex; orientation from its signed area.
    double a2 = 0;
    for (size_t k = 0; k < poly.size(); ++k) {
      const Vec2& p0 = poly[k];
      const Vec2& p1 = poly[(k + 1) % poly.size()];
      a2 += p0.x() * p1.y() - p1.x() * p0.y();
    }
    const double s = a2 >= 0 ? 1 : -1;
    for (size_t k = 0; k < poly.size(); ++k) {
      const Vec2& p0 = poly[k];
      const Vec2 d = poly[(k + 1) % poly.size()] - p0;
      const double len = d.norm();
      if (!(len > 0)) continue;
      const Vec2 out(s * d.y() / len, -s * d.x() / len);  // outward normal
      bool all_out = true;
      for (const Vec2& r : other)
        if (out.dot(r - p0) <= eps) {
          all_out = false;
          break;
        }
      if (all_out) return true;
    }
    return false;
  };
  if (emitter_convex && separated_by_edges(ev, q)) return false;
  // The projection's own edges, when it is (robustly) convex.
  bool convex = true;
  int turn = 0;
  for (size_t k = 0; k < q.size() && convex; ++k) {
    const Vec2 d0 = q[(k + 1) % q.size()] - q[k], d1 = q[(k + 2) % q.size()] - q[(k + 1) % q.size()];
    const double c = d0.x() * d1.y() - d0.y() * d1.x();
    const double scale = d0.norm() * d1.norm();
    if (std::abs(c) <= 1e-12 * scale) continue;
    const int t = c > 0 ? 1 : -1;
    if (turn == 0)
      turn = t;
    else if (t != turn)
      convex = false;
  }
  if (convex && separated_by_edges(q, ev)) return false;
  return true;
}

struct Source {
  Segment2 seg;
  Label label;
  double a[2], b[2];  // double approximations of the endpoints
  double nx, ny, c;   // unit normal and offset of the supporting line, in double
  double err;         // bound on the error of the double distance of a point to that line
};

// Width of the interval of a lazy number: how far its double value may be from the exact one.
double width(const FT& x) {
  const std::pair<double, double> i = CGAL::to_interval(x);
  return i.second - i.first;
}
double width(const Point2& p) { return std::max(width(p.x()), width(p.y())); }

// `reach` bounds the distance along the line at which points are tested (the frame box's size):
// the line's direction is off by at most ~2 w / len, so its distance error grows with reach.
Source make_source(const Point2& a, const Point2& b, Label l, double reach) {
  Source s{Segment2(a, b), l, {}, {}, 0, 0, 0, INFINITY};
  s.a[0] = CGAL::to_double(a.x());
  s.a[1] = CGAL::to_double(a.y());
  s.b[0] = CGAL::to_double(b.x());
  s.b[1] = CGAL::to_double(b.y());
  const double dx = s.b[0] - s.a[0], dy = s.b[1] - s.a[1], len = std::hypot(dx, dy);
  if (len > 0) {
    s.nx = -dy / len;
    s.ny = dx / len;
    s.c = s.nx * s.a[0] + s.ny * s.a[1];
    const double w = std::max(width(a), width(b));
    s.err = 2 * w * (1 + 2 * reach / len) +
            8 * std::numeric_limits<double>::epsilon() * (std::abs(s.a[0]) + std::abs(s.a[1]) + reach);
  }
  return s;
}

// A loop of the result with, for each edge, the label of the source it lies on at each end.
// An edge lies on one line but, when collinear sources meet along it (coplanar or touching
// blockers, P on an event surface), the source under its start may differ from the one under
// its end; each vertex takes the source that actually passes through it.
struct LabelledLoop {
  std::vector<Point2> pts;
  std::vector<Label> start, end;  // edge k -> k+1: source at q_k, source at q_{k+1}
};

// Labels each edge of a result loop with the source (emitter edge or projected blocker edge)
// it lies on. Every result edge of a Boolean operation is a piece of an input edge, so some
// source is exactly collinear with it. A double filter rejects sources that are certainly not
// (an endpoint farther than `thr` from the line, far above the rounding of tight intervals);
// when exactly one source survives it is the one. Otherwise the survivors are decided exactly:
// at each end, the best (see `better`) collinear source that contains that end and extends
// along the edge from it.
// `same_line(a, b)`: the two sources' scene edges lie in one plane through P to the skip
// tolerance, so they project onto one line (see the removal below).
template <class SameLine>
LabelledLoop label_loop(const Polygon2& poly, const std::vector<Source>& sources, double thr,
                        const SameLine& same_line) {
  LabelledLoop L;
  L.pts.assign(poly.vertices_begin(), poly.vertices_end());
  const size_t n = L.pts.size();
  std::vector<double> px(n), py(n), pw(n);
  for (size_t k = 0; k < n; ++k) {
    px[k] = CGAL::to_double(L.pts[k].x());
    py[k] = CGAL::to_double(L.pts[k].y());
    pw[k] = 2 * width(L.pts[k]);
  }
  L.start.resize(n);
  L.end.resize(n);
  std::vector<const Source*> cand;
  for (size_t k = 0; k < n; ++k) {
    const size_t k1 = (k + 1) % n;
    const Point2 &q0 = L.pts[k], &q1 = L.pts[k1];
    cand.clear();
    // A source is certainly not collinear when an endpoint's double distance exceeds thr and
    // thr exceeds the error bound; the filter decides only where all bounds are below thr/2.
    bool filter = true;
    for (const Source& s : sources) {
      const double bound = s.err + std::max(pw[k], pw[k1]);
      if (bound <= 0.5 * thr) {
        if (std::abs(s.nx * px[k] + s.ny * py[k] - s.c) > thr) continue;
        if (std::abs(s.nx * px[k1] + s.ny * py[k1] - s.c) > thr) continue;
      } else {
        filter = false;
      }
      cand.push_back(&s);
    }
    // One surviving line label (a single source, or the two faces' copies of a shared edge):
    // that is the line.
    bool unique = filter && !cand.empty();
    for (const Source* sp : cand)
      unique = unique && sp->label.kind == cand[0]->label.kind && sp->label.id == cand[0]->label.id;
    if (unique) {
      L.start[k] = L.end[k] = cand[0]->label;
      continue;
    }
    std::optional<Label> at0, at1, any;
    for (const Source* sp : cand) {
      const Source& s = *sp;
      const Point2 &a = s.seg.source(), &b = s.seg.target();
      if (!CGAL::collinear(a, b, q0) || !CGAL::collinear(a, b, q1)) continue;
      if (!any || better(s.label, *any)) any = s.label;
      // Contains q0 and reaches towards q1 (an endpoint on q1's side of q0), and symmetrically.
      if ((!at0 || better(s.label, *at0)) && s.seg.has_on(q0) &&
          (CGAL::angle(q1, q0, a) == CGAL::ACUTE || CGAL::angle(q1, q0, b) == CGAL::ACUTE))
        at0 = s.label;
      if ((!at1 || better(s.label, *at1)) && s.seg.has_on(q1) &&
          (CGAL::angle(q0, q1, a) == CGAL::ACUTE || CGAL::angle(q0, q1, b) == CGAL::ACUTE))
        at1 = s.label;
    }
    const Label fallback = any ? *any : Label{};
    L.start[k] = at0 ? *at0 : fallback;
    L.end[k] = at1 ? *at1 : fallback;
  }
  // Remove vertices between collinear edges (not crossings of two lines), except emitter
  // vertices of an emitter with a straight angle (two distinct emitter edges). The merged edge
  // keeps the first edge's start source and the second's end source. Two scene edges in one
  // plane through P within the skip tolerance (the receiver's own edges on its horizon line)
  // are collinear too: the exact sign of their projections' kink is the rounding of the input
  // (a planar receiver's corner is on the line or not depending on the scene's scale, so the
  // lists changed under scaling: docs/ARCHITECTURE.md, robustness policy).
  //
  // A spike or sliver along one line: the boundary arrives along line A, runs less than thr
  // along another line X and leaves along B, where A and B are one line (one source, or two
  // scene edges in one plane through P: same_line). Two lines cross once, so X's piece has no
  // length in the scene as the robustness policy reads it (coplanar within the skip tolerance);
  // what it has, and the sliver between A and B it closes (a desk turned by a few degrees: its
  // top's front and the drawer fronts and handle backs in one plane to ~1e-16, all on a drawer
  // front's horizon), is the rounding of the input, decided point by point, which no mesh edge
  // can follow. The piece and its two vertices go and the loop runs on along A; a loop left
  // with fewer than three vertices was such a sliver alone, and is dropped.
  auto one_line = [&](const Label& a, const Label& b) { return a == b || same_line(a, b); };
  auto tiny = [&](size_t a, size_t b) {
    const double dx = CGAL::to_double(L.pts[b].x()) - CGAL::to_double(L.pts[a].x());
    const double dy = CGAL::to_double(L.pts[b].y()) - CGAL::to_double(L.pts[a].y());
    return std::hypot(dx, dy) <= thr;
  };
  for (bool changed = true; changed && L.pts.size() >= 3;) {
    changed = false;
    const size_t m = L.pts.size();
    for (size_t k = 0; k < m && m > 3; ++k) {
      const size_t kp = (k + m - 1) % m, kn = (k + 1) % m;
      const Label &lin = L.end[kp], &lout = L.start[k];
      if (lin.kind == Label::EmitterEdge && lout.kind == Label::EmitterEdge && lin.id != lout.id) continue;
      if (!same_line(lin, lout) && !CGAL::collinear(L.pts[kp], L.pts[k], L.pts[kn])) continue;
      L.end[kp] = L.end[k];
      L.pts.erase(L.pts.begin() + static_cast<long>(k));
      L.start.erase(L.start.begin() + static_cast<long>(k));
      L.end.erase(L.end.begin() + static_cast<long>(k));
      changed = true;
      break;
    }
    if (changed) continue;
    for (size_t k = 0; k < m; ++k) {
      // Edge k runs from vertex k to kn; the edges before and after it arrive along L.end[kp]
      // and leave along L.start[kn].
      const size_t kp = (k + m - 1) % m, kn = (k + 1) % m;
      const Label &a = L.end[kp], &b = L.start[kn];
      if (!one_line(a, b) || one_line(a, L.start[k]) || one_line(a, L.end[k]) || !tiny(k, kn)) continue;
      if (m <= 4) {  // a sliver alone
        L.pts.clear(), L.start.clear(), L.end.clear();
        return L;
      }
      L.end[kp] = L.end[kn];
      for (const size_t r : {std::max(k, kn), std::min(k, kn)}) {
        L.pts.erase(L.pts.begin() + static_cast<long>(r));
        L.start.erase(L.start.begin() + static_cast<long>(r));
        L.end.erase(L.end.begin() + static_cast<long>(r));
      }
      changed = true;
      break;
    }
  }
  return L;
}

}  // namespace

std::vector<int> closed_object_orientations(const Scene& scene) {
  const int no = static_cast<int>(scene.objects.size());
  std::vector<int> orientation(size_t(no), 0);
  for (ObjectId o = 0; o < no; ++o) {
    const auto& polys = scene.objects[o].polygons;
    if (polys.size() < 4) continue;
    bool closed = true;
    double volume = 0;
    for (PolygonId p : polys) {
      const Polygon& poly = scene.polygons[p];
      const size_t n = poly.vertices.size();
      volume += poly.normal.dot(scene.vertices[poly.vertices[0]]) * poly.area;
      for (size_t k = 0; k < n && closed; ++k) {
        const Edge& e = scene.edges[poly.edges[k]];
        if (e.polygons.size() != 2) {
          closed = false;
          break;
        }
        const PolygonId q = e.polygons[0] == p ? e.polygons[1] : e.polygons[0];
        if (q == p || scene.polygons[q].object != o) {
          closed = false;
          break;
        }
        // Direction of the edge in p and in q must differ.
        const VertexId a = poly.vertices[k], b = poly.vertices[(k + 1) % n];
        const Polygon& pq = scene.polygons[q];
        const size_t m = pq.vertices.size();
        bool opposite = false;
        for (size_t r = 0; r < m; ++r)
          if (pq.vertices[r] == b && pq.vertices[(r + 1) % m] == a) opposite = true;
        if (!opposite) closed = false;
      }
      if (!closed) break;
    }
    // One connected surface (through shared edges), so one orientation holds for all of it and
    // the signed volume's sign says which.
    if (closed) {
      std::vector<PolygonId> stack = {polys[0]};
      std::vector<char> seen(scene.polygons.size(), 0);
      seen[polys[0]] = 1;
      size_t reached = 1;
      while (!stack.empty()) {
        const PolygonId p = stack.back();
        stack.pop_back();
        for (EdgeId e : scene.polygons[p].edges)
          for (PolygonId q : scene.edges[e].polygons)
            if (!seen[q]) {
              seen[q] = 1;
              ++reached;
              stack.push_back(q);
            }
      }
      if (reached != polys.size()) closed = false;
    }
    if (closed && volume != 0) orientation[size_t(o)] = volume > 0 ? 1 : -1;
  }
  return orientation;
}

ExplicitBackprojector::ExplicitBackprojector(const Scene& scene, const RayTracer& tracer)
    : scene_(scene),
      tracer_(tracer),
      tol_(1e-9 * std::max(scene.bounds().extent(), 1e-300)),
      object_orientation_(closed_object_orientations(scene)) {
  const int no = static_cast<int>(scene.objects.size());
  for (const Emitter& em : scene.emitters) {
    EmitterData d;
    const DropAxisFrame ax(em.normal);
    // The outer loop: whatever may touch the emitter touches the region it bounds.
    for (const Vec3& v : em.outer()) d.v2.push_back(ax.to2(v));
    double area2 = 0;
    int turn = 0;
    d.convex = em.hole_begin.empty();
    const size_t m = d.v2.size();
    for (size_t k = 0; k < m; ++k) {
      const Vec2 &p0 = d.v2[k], &p1 = d.v2[(k + 1) % m], &p2 = d.v2[(k + 2) % m];
      area2 += p0.x() * p1.y() - p1.x() * p0.y();
      const double c = (p1 - p0).x() * (p2 - p1).y() - (p1 - p0).y() * (p2 - p1).x();
      const int t = c > 0 ? 1 : (c < 0 ? -1 : 0);
      if (t != 0 && turn != 0 && t != turn) d.convex = false;
      if (t != 0) turn = t;
    }
    (void)area2;
    double umin = INFINITY, umax = -INFINITY, vmin = INFINITY, vmax = -INFINITY;
    for (const Vec2& q : d.v2) {
      umin = std::min(umin, q.x());
      umax = std::max(umax, q.x());
      vmin = std::min(vmin, q.y());
      vmax = std::max(vmax, q.y());
    }
    const double margin = 0.25 * std::max(umax - umin, vmax - vmin) + 1e-6 * (std::abs(umin) + std::abs(vmin) + 1);
    d.bu0 = umin - margin;
    d.bu1 = umax + margin;
    d.bv0 = vmin - margin;
    d.bv1 = vmax + margin;
    const double e_off = em.normal.dot(em.vertices[0]);
    d.back_faces_only.assign(no, 0);
    for (ObjectId o = 0; o < no; ++o) {
      if (object_orientation_[o] == 0) continue;
      bool in_front = true;
      for (PolygonId p : scene.objects[o].polygons)
        for (VertexId v : scene.polygons[p].vertices)
          if (!(em.normal.dot(scene.vertices[v]) - e_off > tol_)) in_front = false;
      d.back_faces_only[o] = in_front;
    }
    emitters_.push_back(std::move(d));
  }
}

namespace {

// Which candidate polygons go into the Booleans, and how (step 1's skip rules and filter).
struct BlockerRules {
  const Scene& scene;
  const Emitter& em;
  const std::vector<Vec2>& emitter_2d;  // emitter vertices in the frame
  bool emitter_convex;
  const std::vector<char>& back_faces_only;  // per object, for this emitter
  const std::vector<int>& orientation;       // per object: +1/-1 closed, 0 open
  double e_off;                              // emitter plane offset (normal . vertex 0)
  double dP;                                 // height of P above the emitter plane, in double
  double tol;                                // 1e-9 of the scene size
  const std::vector<Vec3>& planes;           // planes_through(P) (explicit_filtered.h)
  const Vec3& P;
};

// A blocker's exact projection through P and the labels of its edges.
struct Projected {
  Polygon2 polygon;
  std::vector<Label> labels;
};

// Step 1's skip rules and double filter: the candidates that go on to the projection, in order.
std::vector<PolygonId> select_blockers(const BlockerRules& br, const DropAxisFrame& axes, double bu0, double bu1,
                                       double bv0, double bv1, const Vec3& P,
                                       const std::vector<PolygonId>& candidates) {
  const Scene& scene = br.scene;
  const Emitter& em = br.em;
  std::vector<PolygonId> selected;
  std::vector<Vec3> verts;
  for (PolygonId p : candidates) {
    const Polygon& poly = scene.polygons[p];
    const double side = poly.normal.dot(P) - poly.offset;
    if (std::abs(side) <= br.tol) continue;                                                   // P on its plane
    if (br.back_faces_only[poly.object] && br.orientation[poly.object] * side > 0) continue;  // front face
    verts.clear();
    bool in_front = false;
    for (size_t k = 0; k < poly.vertices.size(); ++k) {
      verts.push_back(scene.vertices[poly.vertices[k]]);
      if (em.normal.dot(verts.back()) - br.e_off > br.tol) in_front = true;
    }
    if (!in_front) continue;  // on or behind the emitter plane
    if (!may_touch_emitter(verts, P, em.normal, br.dP, axes, br.emitter_2d, br.emitter_convex, bu0, bu1, bv0, bv1))
      continue;
    selected.push_back(p);
  }
  return selected;
}

// Step 2: every selected blocker clipped and projected exactly; faces of one object that share edges merged into one
// loop where that is exact. `projected_count` counts the blockers projected (before merging). `covered` is set (and
// nothing returned) when one convex loop contains the whole emitter: nothing is visible.
std::vector<Projected> project_blockers(const Frame& fr, const BlockerRules& br, const std::vector<PolygonId>& selected,
                                        long& projected_count, bool& covered) {
  covered = false;
  const Scene& scene = br.scene;
  const Emitter& em = br.em;
  std::vector<std::pair<ObjectId, QLoop>> loops;
  std::vector<Vec3> verts;
  std::vector<Label> labels;
  std::vector<std::pair<VertexId, HPoint>> cache;  // shared vertices share their exact values
  // A blocker vertex within the skip tolerance of the emitter plane is put on it (W = d_P, so it
  // projects to its own frame coordinates): a blocker hinged on the light shares the light's
  // vertices, but the exact plane through emitter vertex 0 with the rounded normal misses them by
  // a rounding error, which would leave slivers of width 1e-17 between the projected hinge and
  // the emitter edge.
  auto homogeneous = [&](VertexId v) -> const HPoint& {
    for (const auto& c : cache)
      if (c.first == v) return c.second;
    const Vec3& x = scene.vertices[v];
    if (std::abs(em.normal.dot(x) - br.e_off) <= br.tol) {
      const int i = fr.axes.i, j = fr.axes.j;
      cache.emplace_back(v, HPoint{Q(x[i]) * fr.dP, Q(x[j]) * fr.dP, fr.dP});
    } else {
      Q X[3] = {Q(x[0]), Q(x[1]), Q(x[2])};
      // A vertex within tol of a plane through P goes onto it, exactly (explicit_filtered.h,
      // planes_through): the edges in that plane then project onto one line.
      if (const int pl = plane_of_vertex(br.planes, br.P, br.tol, x); pl >= 0) {
        const Vec3& m = br.planes[size_t(pl)];
        const Q M[3] = {Q(m[0]), Q(m[1]), Q(m[2])};
        const Q t = (M[0] * (X[0] - fr.P[0]) + M[1] * (X[1] - fr.P[1]) + M[2] * (X[2] - fr.P[2])) /
                    (M[0] * M[0] + M[1] * M[1] + M[2] * M[2]);
        for (int c = 0; c < 3; ++c) X[c] -= t * M[c];
      }
      cache.emplace_back(v, to_homogeneous(fr, X));
    }
    return cache.back().second;
  };
  projected_count = 0;
  for (PolygonId p : selected) {
    const Polygon& poly = scene.polygons[p];
    verts.clear();
    for (VertexId v : poly.vertices) verts.push_back(scene.vertices[v]);
    labels.clear();
    std::vector<HPoint> h;
    h.reserve(poly.vertices.size() + 4);
    for (size_t k = 0; k < poly.vertices.size(); ++k) {
      labels.push_back(Label{Label::SceneEdge, poly.edges[k]});
      h.push_back(homogeneous(poly.vertices[k]));
    }
    std::optional<QLoop> pr = project_blocker(fr, h, labels, p);
    if (!pr) continue;
    ++projected_count;
    if (verts.size() > 3 && !is_simple_loop(*pr)) {
      // A non-planar polygon seen nearly edge-on: redo it triangle by triangle (each planar,
      // so each projection is simple); polygon edges keep their EdgeId, interior diagonals are
      // Unknown lines (they cancel in the union unless the projection folds there).
      const int n = static_cast<int>(verts.size());
      for (const auto& t : triangulate_polygon(verts, poly.normal)) {
        std::vector<HPoint> th = {h[t[0]], h[t[1]], h[t[2]]};
        std::vector<Label> tl(3);
        for (int k = 0; k < 3; ++k) {
          const int a = t[k], b = t[(k + 1) % 3];
          if (b == (a + 1) % n)
            tl[k] = Label{Label::SceneEdge, poly.edges[a]};
          else if (a == (b + 1) % n)
            tl[k] = Label{Label::SceneEdge, poly.edges[b]};
        }
        if (auto tp = project_blocker(fr, th, tl, p)) loops.emplace_back(-1, std::move(*tp));
      }
      continue;
    }
    loops.emplace_back(poly.object, std::move(*pr));
  }
  // Faces of one object that share edges: merged into one loop where that is exact.
  std::vector<QLoop> final_loops;
  std::stable_sort(loops.begin(), loops.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  for (size_t k = 0; k < loops.size();) {
    size_t e = k;
    std::vector<QLoop> group;
    while (e < loops.size() && loops[e].first == loops[k].first) group.push_back(std::move(loops[e++].second));
    if (loops[k].first >= 0) group = merge_object_loops(std::move(group));
    for (QLoop& L : group) {
      // The emitter minus a region containing it is empty, whatever the other blockers are.
      if (convex_loop_contains(L, br.emitter_2d)) {
        covered = true;
        return {};
      }
      final_loops.push_back(std::move(L));
    }
    k = e;
  }
  std::vector<Projected> projected;
  for (QLoop& L : final_loops) projected.push_back({to_polygon(L), std::move(L.labels)});
  return projected;
}

// Step 3: the emitter (its frame coordinates `epts`, loops as in Emitter) minus the union of
// the projections.
std::vector<PolygonWH2> visible_part(const Emitter& em, const std::vector<Point2>& epts,
                                     const std::vector<Projected>& projected) {
  auto loop = [&](int l) {
    Polygon2 p(epts.begin() + em.loop_begin(l), epts.begin() + em.loop_end(l));
    if (p.orientation() == CGAL::CLOCKWISE) p.reverse_orientation();
    return p;
  };
  // One difference per blocker: on the few small polygons a point sees, k overlays of two
  // polygons cost less than the aggregated join of the k and one overlay (the regularized
  // result is the same set, so the same polygons with holes).
  PolygonSet2 visible(loop(0));
  for (int l = 1; l < em.loops(); ++l) visible.difference(loop(l));  // holes: never emitting
  for (const Projected& pr : projected) {
    if (visible.is_empty()) break;
    visible.difference(pr.polygon);
  }
  std::vector<PolygonWH2> result;
  visible.polygons_with_holes(std::back_inserter(result));
  return result;
}

// Step 4: the bp-element of every vertex of the visible part, from the labels of its two
// incident lines, and the vertices lifted back onto the emitter plane.
void label_visible_part(const Scene& scene, const Vec3& P, double tol, const Frame& fr, const Emitter& em, double e_off,
                        const std::vector<Point2>& epts, const std::vector<Projected>& projected,
                        const std::vector<PolygonWH2>& result, BackprojectionInstance& inst) {
  auto same_line = [&](const Label& a, const Label& b) { return on_one_projected_line(scene, P, tol, a, b); };
  const size_t m = em.vertices.size();
  // Distances in the frame are compared with thr = 1e-9 of the frame's scale.
  const double frame_scale = std::max(
      {std::abs(fr.bu0), std::abs(fr.bu1), std::abs(fr.bv0), std::abs(fr.bv1), fr.bu1 - fr.bu0, fr.bv1 - fr.bv0});
  const double thr = 1e-9 * frame_scale;
  const double reach = std::max(fr.bu1 - fr.bu0, fr.bv1 - fr.bv0);
  std::vector<Source> sources;
  for (size_t k = 0; k < m; ++k)
    sources.push_back(
        make_source(epts[k], epts[size_t(em.next(int(k)))], Label{Label::EmitterEdge, static_cast<int>(k)}, reach));
  for (const Projected& pr : projected) {
    const size_t n = pr.polygon.size();
    for (size_t k = 0; k < n; ++k)
      sources.push_back(make_source(pr.polygon[k], pr.polygon[(k + 1) % n], pr.labels[k], reach));
  }

  const Vec3& nrm = em.normal;
  const int di = fr.axes.i, dj = fr.axes.j, dd = fr.axes.drop;
  auto lift = [&](const Point2& q) {
    Vec3 x;
    x[di] = CGAL::to_double(q.x());
    x[dj] = CGAL::to_double(q.y());
    x[dd] = (e_off - nrm[di] * x[di] - nrm[dj] * x[dj]) / nrm[dd];
    return x;
  };
  auto make_loop = [&](const Polygon2& poly) {
    const LabelledLoop L = label_loop(poly, sources, thr, same_line);
    BpLoop loop;  // empty for a sliver along one line (label_loop)
    const size_t n = L.pts.size();
    for (size_t k = 0; k < n; ++k) {
      const Label& lin = L.end[(k + n - 1) % n];
      const Label& lout = L.start[k];
      BpVertex v;
      v.position = lift(L.pts[k]);
      v.element = element_of(em, lin, lout);
      if (v.element.type == BpElement::Type::EmitterVertex) {
        int vid = v.element.a;
        if (vid < 0) {  // not adjacent (cannot happen for a simple emitter): find the vertex by position
          for (size_t q = 0; q < m; ++q)
            if (epts[q] == L.pts[k]) vid = static_cast<int>(q);
          v.element = BpElement::emitter_vertex(vid);
        }
        if (vid >= 0) v.position = em.vertices[vid];
      }
      loop.vertices.push_back(v);
    }
    return loop;
  };
  for (const PolygonWH2& pwh : result) {
    BpPolygon bp;
    bp.outer = make_loop(pwh.outer_boundary());
    if (bp.outer.vertices.empty()) continue;
    for (auto h = pwh.holes_begin(); h != pwh.holes_end(); ++h)
      if (BpLoop hole = make_loop(*h); !hole.vertices.empty()) bp.holes.push_back(std::move(hole));
    inst.polygons.push_back(std::move(bp));
  }
}

// The scene lines a bp-element names (its scene edges), into out; returns how many (0..2).
int scene_lines(const BpElement& e, int out[2]) {
  if (e.type == BpElement::Type::EmitterEdgeSceneEdge) {
    out[0] = e.b;
    out[1] = -1;
    return 1;
  }
  if (e.type == BpElement::Type::SceneEdgeSceneEdge) {
    out[0] = e.a;
    out[1] = e.b;
    return 2;
  }
  return 0;
}

// Three scene edges through one scene point (within tol of each line: a T-contact, a chair's
// leg standing on a desk's edge) project through P onto three concurrent lines. A boundary
// piece of the visible part along the middle one, from its crossing with the first to its
// crossing with the second, then has the length of the input's rounding: which side of the
// point the third line passes is the rounding of the contact, and it changed when the scene was
// scaled or moved (docs/ARCHITECTURE.md, robustness policy). Such a piece shorter than 1e-6 of
// the emitter's size sqrt(area) is contracted to one vertex named by its two neighbours' lines,
// the vertex the exactly concurrent lines have, placed at the piece's midpoint (within the
// piece's length of their crossing).
void contract_concurrent_pieces(const Scene& scene, double tol, const Emitter& em, BpLoop& loop) {
  auto near_line = [&](const Vec3& x, int e) {
    const Edge& ed = scene.edges[size_t(e)];
    const Vec3 &a = scene.vertices[ed.v0], u = scene.vertices[ed.v1] - a;
    return (x - a).cross(u).norm() <= tol * u.norm();
  };
  auto concurrent = [&](int a, int l, int b) {
    for (const int e : {a, l, b})
      for (const VertexId v : {scene.edges[size_t(e)].v0, scene.edges[size_t(e)].v1}) {
        const Vec3& x = scene.vertices[v];
        if (near_line(x, a) && near_line(x, l) && near_line(x, b)) return true;
      }
    return false;
  };
  const double max_length = 1e-6 * std::sqrt(em.area);
  for (bool changed = true; changed && loop.vertices.size() > 3;) {
    changed = false;
    const size_t n = loop.vertices.size();
    for (size_t k = 0; k < n && !changed; ++k) {
      const size_t k1 = (k + 1) % n;
      const BpVertex &v0 = loop.vertices[k], &v1 = loop.vertices[k1];
      if (v0.element.type != BpElement::Type::SceneEdgeSceneEdge || (v1.position - v0.position).norm() >= max_length)
        continue;
      int l0[2], l1[2];
      if (scene_lines(v1.element, l1) != 2) continue;
      scene_lines(v0.element, l0);
      // The piece's line l is the one both vertices name; a and b are the others.
      for (int i = 0; i < 2 && !changed; ++i)
        for (int j = 0; j < 2 && !changed; ++j) {
          const int l = l0[i], a = l0[1 - i], b = l1[1 - j];
          if (l1[j] != l || l < 0 || a < 0 || b < 0 || a == b || !concurrent(a, l, b)) continue;
          loop.vertices[k].element = BpElement::scene_edge_scene_edge(a, b);
          loop.vertices[k].position = 0.5 * (v0.position + v1.position);
          loop.vertices.erase(loop.vertices.begin() + static_cast<long>(k1));
          changed = true;
        }
    }
  }
}

double distance_to_segment(const Vec3& x, const Vec3& a, const Vec3& b) {
  const Vec3 u = b - a;
  const double uu = u.squaredNorm();
  const double t = uu > 0 ? std::clamp((x - a).dot(u) / uu, 0.0, 1.0) : 0.0;
  return (x - (a + t * u)).norm();
}

// A visible piece lying between two scene edges in one plane through P (on_one_projected_line,
// the labels' rule) is not a region of the visible part: those edges project onto one line, and
// the strip between their projections has the width of the input's rounding (collinear edges of
// two objects, a chair's edge on a desk's, rounded apart when the scene is scaled or moved:
// the piece is there or not by that rounding; docs/ARCHITECTURE.md, robustness policy). Such a
// piece is dropped when it is also thin: its width 2 area / perimeter is below 1e-6 of the
// emitter's size sqrt(area) (on builtin:2desks-2chairs these pieces are at most 1e-10 wide,
// moved 1e4 scene sizes, and every other piece any face's interior point sees is wider than
// 1e-5). Its irradiance is at most that width times its perimeter over two, times Eq. 1's kernel.
void drop_degenerate_pieces(const Scene& scene, const Vec3& P, double tol, const Emitter& em,
                            BackprojectionInstance& inst) {
  auto lines = [](const BpLoop& l, std::vector<int>& out) {
    for (const BpVertex& v : l.vertices) {
      int ls[2];
      const int k = scene_lines(v.element, ls);
      out.insert(out.end(), ls, ls + k);
    }
  };
  auto area_perimeter = [&](const BpLoop& l, const Vec3& o, double& area, double& perimeter) {
    const size_t n = l.vertices.size();
    Vec3 sum = Vec3::Zero();
    for (size_t k = 0; k < n; ++k) {
      const Vec3 a = l.vertices[k].position - o, b = l.vertices[(k + 1) % n].position - o;
      sum += a.cross(b);
      perimeter += (b - a).norm();
    }
    area += 0.5 * sum.dot(em.normal);
  };
  // The pair's own lines must make the piece thin: every vertex lies in the band that a
  // displacement of tol off the plane through P and edge a, at the pair's distance r from P,
  // sweeps on the emitter plane (tol |x - P| / r, doubled). Collinear edges (a T-vertex, two
  // boxes side by side) are on one projected line for every P: without the band, a real strip
  // between one of them and a parallel edge a few tol away would go as well.
  auto within_rounding_band = [&](const BpPolygon& poly, int a, int b) {
    const Edge &ea = scene.edges[size_t(a)], &eb = scene.edges[size_t(b)];
    const Vec3& A = scene.vertices[ea.v0];
    const Vec3 n = (scene.vertices[ea.v1] - A).cross(P - A);
    const double r = std::min(distance_to_segment(P, A, scene.vertices[ea.v1]),
                              distance_to_segment(P, scene.vertices[eb.v0], scene.vertices[eb.v1]));
    if (!(n.norm() > 0) || !(r > 0)) return false;
    const Vec3 nh = n.normalized();
    auto in_band = [&](const BpLoop& l) {
      return std::all_of(l.vertices.begin(), l.vertices.end(), [&](const BpVertex& v) {
        return std::abs(nh.dot(v.position - A)) <= 2 * tol * (v.position - P).norm() / r;
      });
    };
    return in_band(poly.outer) && std::all_of(poly.holes.begin(), poly.holes.end(), in_band);
  };
  const double min_width = 1e-6 * std::sqrt(em.area);
  std::erase_if(inst.polygons, [&](const BpPolygon& poly) {
    if (poly.outer.vertices.empty()) return false;
    double area = 0, perimeter = 0;
    const Vec3 o = poly.outer.vertices[0].position;
    area_perimeter(poly.outer, o, area, perimeter);
    for (const BpLoop& h : poly.holes) area_perimeter(h, o, area, perimeter);
    if (!(2 * area < min_width * perimeter)) return false;
    std::vector<int> ls;
    lines(poly.outer, ls);
    for (const BpLoop& h : poly.holes) lines(h, ls);
    std::sort(ls.begin(), ls.end());
    ls.erase(std::unique(ls.begin(), ls.end()), ls.end());
    for (size_t i = 0; i < ls.size(); ++i)
      for (size_t j = i + 1; j < ls.size(); ++j)
        if (ls[i] >= 0 && ls[j] >= 0 &&
            on_one_projected_line(scene, P, tol, ExplicitLabel{ExplicitLabel::SceneEdge, ls[i]},
                                  ExplicitLabel{ExplicitLabel::SceneEdge, ls[j]}) &&
            within_rounding_band(poly, ls[i], ls[j]))
          return true;
    return false;
  });
  for (BpPolygon& poly : inst.polygons) {
    contract_concurrent_pieces(scene, tol, em, poly.outer);
    for (BpLoop& h : poly.holes) contract_concurrent_pieces(scene, tol, em, h);
  }
}

}  // namespace

BackprojectionInstance ExplicitBackprojector::compute(EmitterId eid, const Vec3& P, Stats* stats) const {
  const Emitter& em = scene_.emitters.at(eid);
  const EmitterData& ed = emitters_.at(eid);
  Stats st;
  st.points = 1;
  BackprojectionInstance inst;
  inst.emitter = eid;

  // The exact emitter plane: normal em.normal through emitter vertex 0. The sign of P's height
  // above it by a double filter (each of the three terms errs by <= 2 kU of its size), exactly
  // when that cannot tell.
  const Vec3& e0 = em.vertices[0];
  Frame fr(em.normal);
  bool exact_frame = false;
  auto make_exact_frame = [&] {
    for (int k = 0; k < 3; ++k) {
      fr.n[k] = Q(em.normal[k]);
      fr.P[k] = Q(P[k]);
    }
    fr.dP = fr.n[0] * (fr.P[0] - Q(e0[0])) + fr.n[1] * (fr.P[1] - Q(e0[1])) + fr.n[2] * (fr.P[2] - Q(e0[2]));
    exact_frame = true;
  };
  const double dPd = em.normal.dot(P - e0);
  double dP_size = 0;
  for (int k = 0; k < 3; ++k) dP_size += std::abs(em.normal[k]) * (std::abs(P[k]) + std::abs(e0[k]));
  const double dP_err = 8 * kU * dP_size + kTiny;
  int side = dPd > dP_err ? 1 : (dPd < -dP_err ? -1 : 0);
  if (side == 0) {
    make_exact_frame();
    side = int(sign_of(fr.dP));
  }
  if (side <= 0) {  // behind or on the emitter plane: it emits nothing towards P
    if (stats) *stats += st;
    return inst;
  }
  fr.bu0 = ed.bu0;
  fr.bu1 = ed.bu1;
  fr.bv0 = ed.bv0;
  fr.bv1 = ed.bv1;
  const double e_off = em.normal.dot(e0);

  // 1. Blockers.
  std::vector<PolygonId> candidates;
  PyramidQueryStats qs;
  tracer_.polygons_in_pyramid(P, em.outer(), candidates, &qs);
  st.blockers_tested = qs.polygons_found;
  st.nodes_visited = qs.nodes_visited;
  const std::vector<Vec3> planes = planes_through(scene_, P, tol_, candidates);
  const BlockerRules rules{scene_, em,  ed.v2, ed.convex, ed.back_faces_only, object_orientation_, e_off, dPd, tol_,
                           planes, P};
  const std::vector<PolygonId> selected =
      select_blockers(rules, fr.axes, fr.bu0, fr.bu1, fr.bv0, fr.bv1, P, candidates);

  // 2–4 by the filtered path where its filters decide every sign (explicit_filtered.h), else
  // exactly.
  if (filtered_path_) {
    double reach = 0;  // the farthest corner of B from P, rounded up
    for (const double u : {fr.bu0, fr.bu1})
      for (const double v : {fr.bv0, fr.bv1}) {
        Vec3 x;
        x[fr.axes.i] = u;
        x[fr.axes.j] = v;
        x[fr.axes.drop] = (e_off - em.normal[fr.axes.i] * u - em.normal[fr.axes.j] * v) / em.normal[fr.axes.drop];
        reach = std::max(reach, (x - P).norm());
      }
    reach = reach * (1 + 1e-6) + 1e3 * tol_;
    const FilteredFrame ff{scene_, em, eid, fr.axes, P, e_off, tol_, fr.bu0, fr.bu1, fr.bv0, fr.bv1, reach, planes};
    bool overlay = false;
    long projected_count = 0;
    if (std::optional<BackprojectionInstance> r = filtered_backprojection(ff, selected, projected_count, overlay)) {
      inst = std::move(*r);
      drop_degenerate_pieces(scene_, P, tol_, em, inst);
      canonicalize(inst);
      st.blockers_projected = projected_count;
      st.exact_computations = overlay;
      st.filtered = 1;
      if (stats) *stats += st;
      return inst;
    }
  }
  if (!exact_frame) make_exact_frame();
  bool covered = false;
  const std::vector<Projected> projected = project_blockers(fr, rules, selected, st.blockers_projected, covered);
  if (covered) {
    canonicalize(inst);
    if (stats) *stats += st;
    return inst;
  }
  if (projected.empty()) {
    inst = full_instance(eid, em);
    if (stats) *stats += st;
    return inst;
  }
  st.exact_computations = 1;

  // 3. Booleans, 4. labels.
  std::vector<Point2> epts;
  for (const Vec3& v : em.vertices) {
    const Vec2 q = fr.axes.to2(v);
    epts.emplace_back(q.x(), q.y());
  }
  label_visible_part(scene_, P, tol_, fr, em, e_off, epts, projected, visible_part(em, epts, projected), inst);
  drop_degenerate_pieces(scene_, P, tol_, em, inst);
  canonicalize(inst);
  if (stats) *stats += st;
  return inst;
}

RGB ExplicitBackprojector::irradiance(const Vec3& P, const Vec3& n, Stats* stats) const {
  RGB E = RGB::Zero();
  for (EmitterId e = 0; e < static_cast<EmitterId>(scene_.emitters.size()); ++e) {
    const Emitter& em = scene_.emitters[e];
    if (!(em.normal.dot(P) - em.offset > 0)) continue;
    E += penumbra::irradiance(compute(e, P, stats), em, P, n);
  }
  return E;
}

}  // namespace penumbra

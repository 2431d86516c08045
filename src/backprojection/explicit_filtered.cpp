// The filtered path of the explicit backprojection (see explicit_filtered.h).
#include "backprojection/explicit_filtered.h"

#include <algorithm>
#include <array>
#include <cmath>

#include "geometry/predicates.h"

namespace penumbra {

bool on_one_projected_line(const Scene& scene, const Vec3& P, double tol, const ExplicitLabel& a,
                           const ExplicitLabel& b) {
  if (a.kind != ExplicitLabel::SceneEdge || b.kind != ExplicitLabel::SceneEdge || a.id == b.id) return false;
  const Edge &ea = scene.edges[size_t(a.id)], &eb = scene.edges[size_t(b.id)];
  const Vec3 &A = scene.vertices[ea.v0], u = scene.vertices[ea.v1] - A;
  const Vec3 &C = scene.vertices[eb.v0], &D = scene.vertices[eb.v1];
  const Vec3 nc = u.cross(C - A), nd = u.cross(D - A);
  const bool c_far = nc.norm() >= nd.norm();
  const Vec3 n = c_far ? nc : nd;
  const double len = n.norm(), ul = u.norm();
  if (!(ul > 0)) return false;
  if (len <= tol * ul) return true;  // b on a's line
  return std::abs(n.dot((c_far ? D : C) - A)) <= tol * len && std::abs(n.dot(P - A)) <= tol * len;
}

std::vector<Vec3> planes_through(const Scene& scene, const Vec3& P, double tol,
                                 const std::vector<PolygonId>& candidates) {
  std::vector<PolygonId> on;
  for (PolygonId p : candidates)
    if (std::abs(scene.polygons[p].normal.dot(P) - scene.polygons[p].offset) <= tol) on.push_back(p);
  std::sort(on.begin(), on.end());
  std::vector<Vec3> planes;
  for (PolygonId p : on) {
    const Vec3& n = scene.polygons[p].normal;
    if (std::none_of(planes.begin(), planes.end(), [&](const Vec3& m) { return m.cross(n).norm() <= 1e-9; }))
      planes.push_back(n);
  }
  return planes;
}

int plane_of_vertex(const std::vector<Vec3>& planes, const Vec3& P, double tol, const Vec3& x) {
  for (size_t k = 0; k < planes.size(); ++k)
    if (std::abs(planes[k].dot(x - P)) <= tol) return int(k);
  return -1;
}

BpElement element_of(const Emitter& em, const ExplicitLabel& lin, const ExplicitLabel& lout) {
  auto line = [](const ExplicitLabel& l) {
    switch (l.kind) {
      case ExplicitLabel::SceneEdge:
        return l.id;
      case ExplicitLabel::Trace:
        return plane_trace_id(l.id);
      default:
        return kUnknownSceneLine;
    }
  };
  if (lin.kind == ExplicitLabel::EmitterEdge && lout.kind == ExplicitLabel::EmitterEdge) {
    const int a = lin.id, b = lout.id;
    return BpElement::emitter_vertex(b == em.next(a) ? b : (a == em.next(b) ? a : -1));
  }
  if (lin.kind == ExplicitLabel::EmitterEdge) return BpElement::emitter_edge_scene_edge(lin.id, line(lout));
  if (lout.kind == ExplicitLabel::EmitterEdge) return BpElement::emitter_edge_scene_edge(lout.id, line(lin));
  return BpElement::scene_edge_scene_edge(line(lin), line(lout));
}

namespace {

// A double with a bound on its distance from the exact value it stands for. Each operation adds
// its own rounding (<= 2^-53 of the result; kU doubles it) to the propagated bounds, and kGrow
// covers the rounding of the bound's own computation; kTiny covers underflow.
constexpr double kU = 0x1p-52;
constexpr double kGrow = 1 + 0x1p-48;
constexpr double kTiny = 1e-300;
struct Ed {
  double v = 0, e = 0;
};
// Thrown (and caught in filtered_backprojection) when a filter cannot decide.
struct Undecided {};
// Bounds of the exact value, rounded outwards.
inline double upper(Ed x) { return x.v + x.e + 2 * kU * (std::abs(x.v) + x.e) + kTiny; }
inline double lower(Ed x) { return x.v - x.e - 2 * kU * (std::abs(x.v) + x.e) - kTiny; }
// An exact zero (0 with bound 0) stays exact: a point at P's height has W = 0 exactly (explicit.h
// step 2), and the clips must see that.
inline bool exact_zero(Ed a) { return a.v == 0 && a.e == 0; }
[[gnu::always_inline]] inline Ed operator+(Ed a, Ed b) {
  if (exact_zero(a)) return b;
  if (exact_zero(b)) return a;
  const double v = a.v + b.v;
  if (v == 0 && a.e == 0 && b.e == 0) return {0, 0};  // a sum of doubles that rounds to 0 is 0
  return {v, (a.e + b.e + kU * std::abs(v)) * kGrow + kTiny};
}
[[gnu::always_inline]] inline Ed operator-(Ed a, Ed b) { return a + Ed{-b.v, b.e}; }
[[gnu::always_inline]] inline Ed operator*(Ed a, Ed b) {
  if (exact_zero(a) || exact_zero(b)) return {0, 0};
  const double v = a.v * b.v;
  return {v, (std::abs(a.v) * b.e + std::abs(b.v) * a.e + a.e * b.e + kU * std::abs(v)) * kGrow + kTiny};
}
[[gnu::always_inline]] inline Ed operator/(Ed a, Ed b) {
  if (!(std::abs(b.v) > b.e)) throw Undecided{};  // the divisor's sign must be certain
  const double v = a.v / b.v;
  const double lo = (std::abs(b.v) - b.e) / kGrow;
  return {v, ((a.e + std::abs(v) * b.e) / lo + kU * std::abs(v)) * kGrow + kTiny};
}
inline Ed exact(double x) { return {x, 0}; }
// +1 / -1 when certain, 0 when the bound cannot tell.
inline int sign(Ed x) { return x.v > x.e ? 1 : (x.v < -x.e ? -1 : 0); }

inline int certain(Ed x) {
  const int s = sign(x);
  if (s == 0) throw Undecided{};
  return s;
}
// The same where an exact zero is a valid answer (a clip plane through a point at infinity).
inline int certain_or_zero(Ed x) { return exact_zero(x) ? 0 : certain(x); }

// A point of the frame, identified by the scene features that make it: a scene vertex
// projected, an emitter vertex, or a clip crossing (the edge's label and the clip plane). Points
// with the same id are the same point exactly; points with different ids are told apart by
// their coordinates (or the filter gives up).
struct Pt {
  Ed x, y;
  uint64_t id;
};
uint64_t vertex_id(VertexId v) { return (uint64_t(1) << 60) | uint64_t(uint32_t(v)); }
uint64_t emitter_vertex_id(int k) { return (uint64_t(2) << 60) | uint64_t(uint32_t(k)); }
uint64_t clip_id(const ExplicitLabel& edge, int plane, PolygonId polygon) {
  // A scene edge crosses a clip plane at one point whichever face it belongs to; a cut edge
  // (trace or cone) belongs to its polygon alone.
  // (A cone cut edge's id is its clip plane, so the cut edges of one polygon differ.)
  const uint64_t owner =
      edge.kind == ExplicitLabel::SceneEdge
          ? uint64_t(uint32_t(edge.id))
          : (uint64_t(uint32_t(polygon)) << 4) | uint64_t(edge.kind == ExplicitLabel::Cone ? edge.id : 0);
  return (uint64_t(3 + edge.kind) << 60) | (uint64_t(plane) << 56) | (owner & ((uint64_t(1) << 56) - 1));
}
// (b - a) x (c - a), its bound propagated as the Ed operations would, in one expression.
Ed orient(const Pt& a, const Pt& b, const Pt& c) {
  const double dx1 = b.x.v - a.x.v, dy2 = c.y.v - a.y.v, dy1 = b.y.v - a.y.v, dx2 = c.x.v - a.x.v;
  const double ex1 = (b.x.e + a.x.e + kU * std::abs(dx1)) * kGrow + kTiny,
               ey2 = (c.y.e + a.y.e + kU * std::abs(dy2)) * kGrow + kTiny,
               ey1 = (b.y.e + a.y.e + kU * std::abs(dy1)) * kGrow + kTiny,
               ex2 = (c.x.e + a.x.e + kU * std::abs(dx2)) * kGrow + kTiny;
  const double p1 = dx1 * dy2, p2 = dy1 * dx2, v = p1 - p2;
  const double e1 = (std::abs(dx1) * ey2 + std::abs(dy2) * ex1 + ex1 * ey2 + kU * std::abs(p1)) * kGrow + kTiny,
               e2 = (std::abs(dy1) * ex2 + std::abs(dx2) * ey1 + ey1 * ex2 + kU * std::abs(p2)) * kGrow + kTiny;
  return {v, (e1 + e2 + kU * std::abs(v)) * kGrow + kTiny};
}

// A homogeneous point (U/W, V/W) of the frame with its id; `on_plane` for a blocker vertex put
// on the emitter plane (W = d_P, its own frame coordinates: exact).
struct HPt {
  Ed U, V, W;
  uint64_t id;
  bool on_plane = false;
  double x = 0, y = 0;  // the exact frame coordinates when on_plane
};

// A projected polygon: counter-clockwise or clockwise (sigma) loop, labels[k] on edge k -> k+1.
struct Poly {
  PolygonId polygon = -1;  // the scene polygon (-1: the emitter)
  std::vector<int> pts;    // indices into the point table
  std::vector<ExplicitLabel> labels;
  int sigma = 1;
  double xlo = -INFINITY, xhi = INFINITY, ylo = -INFINITY, yhi = INFINITY;  // bounding box, rounded outwards
};

struct Overlay {
  const Scene& scene;
  Vec3 P;
  std::vector<Pt> pts;
  std::vector<Poly> polys;  // polys[0] is the emitter
  // Coincident scene vertices (objects touching at a vertex) are one point, and so are the clip
  // crossings of coincident scene edges with one plane.
  bool same(uint64_t x, uint64_t y) const {
    if (x == y) return true;
    const uint64_t kind = x >> 56, low_mask = (uint64_t(1) << 56) - 1;
    if (kind != y >> 56) return false;
    const auto& V = scene.vertices;
    if (kind >> 4 == 1) return V[VertexId(x & low_mask)] == V[VertexId(y & low_mask)];
    if (kind >> 4 == 3 + ExplicitLabel::SceneEdge) {
      const Edge &a = scene.edges[EdgeId(x & low_mask)], &b = scene.edges[EdgeId(y & low_mask)];
      if ((V[a.v0] == V[b.v0] && V[a.v1] == V[b.v1]) || (V[a.v0] == V[b.v1] && V[a.v1] == V[b.v0])) return true;
      // A cone plane passes through P: two edges whose planes through P are one (edges around
      // the face P lies on) cross it where their common projected line crosses its line.
      return (kind & 15) != 0 && orient3d(P, V[a.v0], V[a.v1], V[b.v0]) == 0 &&
             orient3d(P, V[a.v0], V[a.v1], V[b.v1]) == 0;
    }
    return false;
  }
  int point(const Pt& p) {
    for (size_t k = 0; k < pts.size(); ++k)
      if (same(pts[k].id, p.id)) return int(k);
    pts.push_back(p);
    return int(pts.size()) - 1;
  }
};

// Crossing-number point-in-polygon of m with the ray from m along +x (swap: along +y), every
// comparison certain.
bool inside_ray(const Overlay& ov, const Poly& r, const Pt& m, bool swap) {
  auto X = [swap](const Pt& p) { return swap ? p.y : p.x; };
  auto Y = [swap](const Pt& p) { return swap ? p.x : p.y; };
  bool in = false;
  const size_t n = r.pts.size();
  for (size_t k = 0; k < n; ++k) {
    const Pt& a = ov.pts[r.pts[k]];
    const Pt& b = ov.pts[r.pts[(k + 1) % n]];
    const bool a_above = certain(Y(a) - Y(m)) > 0, b_above = certain(Y(b) - Y(m)) > 0;
    if (a_above == b_above) continue;
    // Upward edge: the crossing is beyond m when m is left of the edge; downward: when right.
    const int o = certain((X(b) - X(a)) * (Y(m) - Y(a)) - (Y(b) - Y(a)) * (X(m) - X(a)));
    if ((b_above && o > 0) || (a_above && o < 0)) in = !in;
  }
  return in;
}
// The same, whichever ray decides (a vertex level with m along one axis is rarely level along
// both).
bool inside(const Overlay& ov, const Poly& r, const Pt& m) {
  if (upper(m.x) < r.xlo || lower(m.x) > r.xhi || upper(m.y) < r.ylo || lower(m.y) > r.yhi) return false;
  try {
    return inside_ray(ov, r, m, false);
  } catch (const Undecided&) { return inside_ray(ov, r, m, true); }
}

// Sutherland–Hodgman keeping f <= 0, with the signs of the exact path's clip (explicit.cpp)
// decided by filters. `fs` gives a vertex's sign (certain or throws), `fv` its value, `on_plane`
// rewrites a crossing's coordinate the plane fixes (U = b W on a cone plane, exactly: so a point
// at infinity, W = 0, keeps U = 0 exactly).
template <class FS, class FV, class ON>
void clip(std::vector<HPt>& h, std::vector<ExplicitLabel>& labels, std::vector<HPt>& op, std::vector<ExplicitLabel>& ol,
          FS fs, FV fv, ON on_plane, ExplicitLabel cut, int plane, PolygonId polygon) {
  const size_t n = h.size();
  if (n == 0) return;
  int sg[64];
  bool any_out = false, any_in = false;
  for (size_t k = 0; k < n; ++k) {
    sg[k] = fs(h[k]);
    (sg[k] > 0 ? any_out : any_in) = true;
  }
  if (!any_out) return;
  op.clear();
  ol.clear();
  if (any_in) {
    // The crossing as in the exact path, a positive multiple of the point (no division).
    auto cross = [&](size_t a, size_t b) {
      const Ed sa = fv(h[a]), sb = fv(h[b]);
      const HPt &pa = h[a], &pb = h[b];
      const ExplicitLabel& edge = labels[a];
      HPt c;
      if (sg[a] > 0)
        c = HPt{sa * pb.U - sb * pa.U, sa * pb.V - sb * pa.V, sa * pb.W - sb * pa.W, 0};
      else
        c = HPt{sb * pa.U - sa * pb.U, sb * pa.V - sa * pb.V, sb * pa.W - sa * pb.W, 0};
      c.id = clip_id(edge, plane, polygon);
      on_plane(c);  // the crossing lies on the clip plane exactly
      return c;
    };
    emit_clipped(h, sg, labels, cut, cross, op, ol);
  }
  h.swap(op);
  labels.swap(ol);
}

// A segment of the overlay: an edge of one or more polygons between two points (the edges of
// two faces along their shared scene edge are one segment), with the crossings on it.
struct Source {
  int poly;
  int dir;  // +1: the polygon traverses the segment from a to b, -1: from b to a
  ExplicitLabel label;
};
struct Segment {
  int a, b;
  std::vector<Source> sources;
  std::vector<std::pair<Ed, int>> crossings;  // (parameter along a -> b, point)
  EdgeId edge = -1;                           // the scene edge it lies on (first source), if any
  int delta = 0;                              // +1 when a -> b runs from edge.v0 towards edge.v1
};

struct BoundaryPiece {
  int from, to;
  int segment;  // its line class
  ExplicitLabel label;
};

BackprojectionInstance run(const FilteredFrame& fr, const std::vector<PolygonId>& blockers, long& projected,
                           bool& overlay_needed) {
  const Scene& scene = fr.scene;
  const Emitter& em = fr.emitter;
  const int i = fr.axes.i, j = fr.axes.j;
  BackprojectionInstance inst;
  inst.emitter = fr.emitter_id;
  const Vec3& e0 = em.vertices[0];
  const Vec3& nv = em.normal;
  const Ed n[3] = {exact(nv[0]), exact(nv[1]), exact(nv[2])};
  const Ed P[3] = {exact(fr.P[0]), exact(fr.P[1]), exact(fr.P[2])};
  const Ed dP = n[0] * (P[0] - exact(e0[0])) + n[1] * (P[1] - exact(e0[1])) + n[2] * (P[2] - exact(e0[2]));
  if (certain(dP) < 0) throw Undecided{};  // the caller has checked d_P > 0 exactly
  // The exact path's distance threshold in the frame (explicit.cpp, label_visible_part).
  const double thr = 1e-9 * std::max({std::abs(fr.bu0), std::abs(fr.bu1), std::abs(fr.bv0), std::abs(fr.bv1),
                                      fr.bu1 - fr.bu0, fr.bv1 - fr.bv0});

  Overlay ov{scene, fr.P, {}, {}};
  // The emitter, as polygon 0.
  {
    Poly E;
    const int m = int(em.vertices.size());
    for (int k = 0; k < m; ++k) {
      const Vec2 q = fr.axes.to2(em.vertices[k]);
      E.pts.push_back(ov.point(Pt{exact(q.x()), exact(q.y()), emitter_vertex_id(k)}));
      E.labels.push_back(ExplicitLabel{ExplicitLabel::EmitterEdge, k});
    }
    ov.polys.push_back(std::move(E));
  }
  const Ed bu0 = exact(fr.bu0), bu1 = exact(fr.bu1), bv0 = exact(fr.bv0), bv1 = exact(fr.bv1);
  projected = 0;
  std::vector<HPt> h, h0, op;  // scratch, reused across blockers
  std::vector<ExplicitLabel> labels, l0, ol;
  for (PolygonId p : blockers) {
    const Polygon& poly = scene.polygons[p];
    h.clear();
    labels.clear();
    if (poly.vertices.size() > 48) throw Undecided{};
    for (size_t k = 0; k < poly.vertices.size(); ++k) {
      const VertexId v = poly.vertices[k];
      const Vec3& x = scene.vertices[v];
      HPt q;
      q.id = vertex_id(v);
      if (std::abs(nv.dot(x) - fr.e_off) <= fr.tol) {  // put on the emitter plane (explicit.cpp)
        q.on_plane = true;
        q.x = x[i];
        q.y = x[j];
        q.U = exact(x[i]) * dP;
        q.V = exact(x[j]) * dP;
        q.W = dP;
      } else {
        Ed X[3] = {exact(x[0]), exact(x[1]), exact(x[2])};
        if (const int pl = plane_of_vertex(fr.planes, fr.P, fr.tol, x); pl >= 0) {
          // Put on the plane through P (explicit.h step 2), as the exact path does.
          const Vec3& m = fr.planes[size_t(pl)];
          const Ed M[3] = {exact(m[0]), exact(m[1]), exact(m[2])};
          const Ed t = (M[0] * (X[0] - P[0]) + M[1] * (X[1] - P[1]) + M[2] * (X[2] - P[2])) /
                       (M[0] * M[0] + M[1] * M[1] + M[2] * M[2]);
          for (int c = 0; c < 3; ++c) X[c] = X[c] - t * M[c];
        }
        const Ed w = n[0] * (P[0] - X[0]) + n[1] * (P[1] - X[1]) + n[2] * (P[2] - X[2]);
        q.U = P[i] * w + (X[i] - P[i]) * dP;
        q.V = P[j] * w + (X[j] - P[j]) * dP;
        q.W = w;
      }
      h.push_back(q);
      labels.push_back(ExplicitLabel{ExplicitLabel::SceneEdge, poly.edges[k]});
    }
    // A polygon in the slab W <= delta of P's height (delta tiny) meets the cone over B only
    // within R delta / d_P of P (R: the farthest corner of B from P); farther away it projects
    // to nothing, which the clips below could not tell for the edges nearly at P's height.
    {
      double delta = -INFINITY;
      for (const HPt& q : h) delta = std::max(delta, upper(q.W));
      if (delta <= 0) continue;  // behind P: nothing of it is in the cone
      if (delta < 1e-6 * dP.v) {
        double lo[3] = {INFINITY, INFINITY, INFINITY}, hi[3] = {-INFINITY, -INFINITY, -INFINITY};
        for (VertexId v : poly.vertices)
          for (int k = 0; k < 3; ++k) {
            lo[k] = std::min(lo[k], scene.vertices[v][k]);
            hi[k] = std::max(hi[k], scene.vertices[v][k]);
          }
        double d2 = 0;
        for (int k = 0; k < 3; ++k) {
          const double g = std::max({lo[k] - fr.P[k], fr.P[k] - hi[k], 0.0});
          d2 += g * g;
        }
        if (std::sqrt(d2) * (1 - 1e-9) > fr.cone_reach * delta / lower(dP) * (1 + 1e-9)) continue;
      }
    }
    // The clips of the exact path. A vertex on the emitter plane has W = d_P exactly, so its
    // signs are those of its own coordinates against the plane and the box. The clipped polygon
    // is the intersection with the five half-spaces whatever their order; where a crossing
    // nearly at infinity (an edge nearly at P's height) leaves a sign undecided in one order,
    // the other order may clip it away first.
    auto sgn_of = [](double a, double b) { return a > b ? 1 : (a < b ? -1 : 0); };
    auto cone = [](int plane) { return ExplicitLabel{ExplicitLabel::Cone, plane}; };
    auto clip_plane = [&](std::vector<HPt>& hh, std::vector<ExplicitLabel>& ll, int plane) {
      switch (plane) {
        case 0:
          clip(
              hh, ll, op, ol, [&](const HPt& q) { return q.on_plane ? 0 : certain_or_zero(q.W - dP); },
              [&](const HPt& q) { return q.W - dP; }, [](HPt&) {}, ExplicitLabel{ExplicitLabel::Trace, p}, 0, p);
          break;
        case 1:
          clip(
              hh, ll, op, ol,
              [&](const HPt& q) { return q.on_plane ? sgn_of(q.x, fr.bu1) : certain_or_zero(q.U - bu1 * q.W); },
              [&](const HPt& q) { return q.U - bu1 * q.W; }, [&](HPt& c) { c.U = bu1 * c.W; }, cone(1), 1, p);
          break;
        case 2:
          clip(
              hh, ll, op, ol,
              [&](const HPt& q) { return q.on_plane ? sgn_of(fr.bu0, q.x) : certain_or_zero(bu0 * q.W - q.U); },
              [&](const HPt& q) { return bu0 * q.W - q.U; }, [&](HPt& c) { c.U = bu0 * c.W; }, cone(2), 2, p);
          break;
        case 3:
          clip(
              hh, ll, op, ol,
              [&](const HPt& q) { return q.on_plane ? sgn_of(q.y, fr.bv1) : certain_or_zero(q.V - bv1 * q.W); },
              [&](const HPt& q) { return q.V - bv1 * q.W; }, [&](HPt& c) { c.V = bv1 * c.W; }, cone(3), 3, p);
          break;
        default:
          clip(
              hh, ll, op, ol,
              [&](const HPt& q) { return q.on_plane ? sgn_of(fr.bv0, q.y) : certain_or_zero(bv0 * q.W - q.V); },
              [&](const HPt& q) { return bv0 * q.W - q.V; }, [&](HPt& c) { c.V = bv0 * c.W; }, cone(4), 4, p);
      }
    };
    {
      h0 = h;
      l0 = labels;
      try {
        for (int plane : {0, 1, 2, 3, 4}) clip_plane(h, labels, plane);
      } catch (const Undecided&) {
        h = h0;
        labels = l0;
        for (int plane : {0, 3, 4, 1, 2}) clip_plane(h, labels, plane);
      }
    }
    if (h.size() < 3) continue;
    Poly B;
    B.polygon = p;
    for (const HPt& q : h) {
      if (certain_or_zero(q.W) <= 0) break;  // contains P: the exact path drops it (never inside the cone)
      const Pt pt = q.on_plane ? Pt{exact(q.x), exact(q.y), q.id} : Pt{q.U / q.W, q.V / q.W, q.id};
      B.pts.push_back(ov.point(pt));
    }
    if (B.pts.size() < h.size()) continue;
    B.labels = labels;
    for (size_t a = 0; a < B.pts.size(); ++a)  // one id, one point (see clip_id)
      for (size_t b = a + 1; b < B.pts.size(); ++b)
        if (B.pts[a] == B.pts[b]) throw Undecided{};
    // Consecutive points must be certainly apart (the exact path drops repeated points).
    const size_t nb = B.pts.size();
    for (size_t k = 0; k < nb; ++k) {
      const Pt &a = ov.pts[B.pts[k]], &b = ov.pts[B.pts[(k + 1) % nb]];
      if (a.id == b.id || (sign(a.x - b.x) == 0 && sign(a.y - b.y) == 0)) throw Undecided{};
    }
    // Orientation (the exact path drops loops of zero area); a polygon of more than three
    // vertices must project strictly convex (the exact path checks it for simplicity).
    Ed area;
    for (size_t k = 1; k + 1 < nb; ++k) area = area + orient(ov.pts[B.pts[0]], ov.pts[B.pts[k]], ov.pts[B.pts[k + 1]]);
    B.sigma = certain(area);
    if (poly.vertices.size() > 3)
      for (size_t k = 0; k < nb; ++k)
        if (certain(orient(ov.pts[B.pts[k]], ov.pts[B.pts[(k + 1) % nb]], ov.pts[B.pts[(k + 2) % nb]])) != B.sigma)
          throw Undecided{};
    ++projected;
    ov.polys.push_back(std::move(B));
  }
  if (ov.polys.size() == 1) return full_instance(fr.emitter_id, em);

  // Bounding boxes; the emitter's orientation.
  for (Poly& r : ov.polys) {
    r.xlo = r.ylo = INFINITY;
    r.xhi = r.yhi = -INFINITY;
    for (int k : r.pts) {
      const Pt& q = ov.pts[k];
      r.xlo = std::min(r.xlo, lower(q.x));
      r.xhi = std::max(r.xhi, upper(q.x));
      r.ylo = std::min(r.ylo, lower(q.y));
      r.yhi = std::max(r.yhi, upper(q.y));
    }
  }
  {
    Poly& E = ov.polys[0];
    Ed area;
    for (size_t k = 1; k + 1 < E.pts.size(); ++k)
      area = area + orient(ov.pts[E.pts[0]], ov.pts[E.pts[k]], ov.pts[E.pts[k + 1]]);
    E.sigma = certain(area);
  }
  const Poly& E = ov.polys[0];
  // One convex projection containing the emitter: nothing is visible (as in the exact path).
  for (size_t r = 1; r < ov.polys.size(); ++r) {
    const Poly& B = ov.polys[r];
    const size_t nb = B.pts.size();
    bool convex = true;
    for (size_t k = 0; k < nb && convex; ++k)
      convex = sign(orient(ov.pts[B.pts[k]], ov.pts[B.pts[(k + 1) % nb]], ov.pts[B.pts[(k + 2) % nb]])) == B.sigma;
    if (!convex) continue;
    bool contains = true;
    for (size_t k = 0; k < nb && contains; ++k)
      for (int ev : E.pts)
        if (sign(orient(ov.pts[B.pts[k]], ov.pts[B.pts[(k + 1) % nb]], ov.pts[ev])) != B.sigma) {
          contains = false;
          break;
        }
    if (contains) return inst;
  }
  overlay_needed = true;

  // Segments: every edge that may meet the emitter's box, shared edges once.
  auto box_misses_emitter = [&](const Pt& a, const Pt& b) {
    return (upper(a.x) < E.xlo && upper(b.x) < E.xlo) || (lower(a.x) > E.xhi && lower(b.x) > E.xhi) ||
           (upper(a.y) < E.ylo && upper(b.y) < E.ylo) || (lower(a.y) > E.yhi && lower(b.y) > E.yhi);
  };
  std::vector<Segment> segs;
  for (size_t r = 0; r < ov.polys.size(); ++r) {
    const Poly& R = ov.polys[r];
    const size_t nr = R.pts.size();
    for (size_t k = 0; k < nr; ++k) {
      const int a = R.pts[k], b = R.pts[(k + 1) % nr];
      if (r > 0 && box_misses_emitter(ov.pts[a], ov.pts[b])) continue;
      bool found = false;
      for (Segment& s : segs) {
        if ((s.a == a && s.b == b) || (s.a == b && s.b == a)) {
          for (const Source& src : s.sources)
            if (src.poly == int(r)) throw Undecided{};  // a polygon along a segment twice
          s.sources.push_back(Source{int(r), s.a == a ? 1 : -1, R.labels[k]});
          found = true;
          break;
        }
      }
      if (found) continue;
      Segment sg{a, b, {Source{int(r), 1, R.labels[k]}}, {}};
      if (R.labels[k].kind == ExplicitLabel::SceneEdge && R.polygon >= 0) {
        // Which way a -> b runs along the scene edge (the polygon's own traversal of it).
        const Polygon& poly = scene.polygons[R.polygon];
        const Edge& e = scene.edges[R.labels[k].id];
        for (size_t q = 0; q < poly.edges.size(); ++q)
          if (poly.edges[q] == R.labels[k].id) sg.delta = poly.vertices[q] == e.v0 ? 1 : -1;
        sg.edge = sg.delta ? R.labels[k].id : -1;
      }
      segs.push_back(std::move(sg));
    }
  }
  // The exact side of point c of the line of segment s, where the double filter cannot tell:
  // for a piece of scene edge (v0, v1) and a projected scene vertex x (W > 0), the sign of the
  // frame orientation is sign(det M) delta orient3d(P, v0, v1, x), H(x) = M (x - P) being the
  // homogeneous projection (explicit.h step 2), det M = -d_P^2 n_drop eps(i, j, drop); a clip
  // point inside scene edge (w0, w1) is a positive combination of w0 and w1. An emitter vertex
  // lies on the emitter plane (W = d_P > 0) and is its own projection, so the same holds with an
  // emitter edge as (v0, v1) or an emitter vertex as x: a face's interior point beside an
  // emitter-vertex x scene-edge wedge puts the vertex within the filter's bound of the edge's
  // projected line, and those points went the exact CGAL way before.
  const int perm = (fr.axes.i + 1) % 3 == fr.axes.j ? 1 : -1;  // eps(i, j, drop)
  const int det_m = -(nv[fr.axes.drop] > 0 ? 1 : -1) * perm;
  auto side = [&](size_t si, int c) {
    const Segment& s = segs[si];
    if (c == s.a || c == s.b) return 0;
    const int f = sign(orient(ov.pts[s.a], ov.pts[s.b], ov.pts[c]));
    if (f != 0) return f;
    // Two points of s's line, its segment running from v0 to v1 when delta = 1.
    const Vec3 *v0, *v1;
    int delta = s.delta;
    if (s.edge >= 0) {
      const Edge& e = scene.edges[s.edge];
      v0 = &scene.vertices[e.v0], v1 = &scene.vertices[e.v1];
    } else if (ov.pts[s.a].id >> 60 == 2 && ov.pts[s.b].id >> 60 == 2) {
      // An emitter edge.
      v0 = &fr.emitter.vertices[size_t(ov.pts[s.a].id & 0xffffffffu)];
      v1 = &fr.emitter.vertices[size_t(ov.pts[s.b].id & 0xffffffffu)];
      delta = 1;
    } else {
      throw Undecided{};
    }
    const uint64_t id = ov.pts[c].id, kind = id >> 60, low = id & ((uint64_t(1) << 56) - 1);
    int o;
    if (kind == 1) {
      o = orient3d(fr.P, *v0, *v1, scene.vertices[VertexId(low)]);
    } else if (kind == 2) {
      o = orient3d(fr.P, *v0, *v1, fr.emitter.vertices[size_t(low)]);
    } else if (kind == 3 + ExplicitLabel::SceneEdge) {
      const Edge& w = scene.edges[EdgeId(low)];
      const int o0 = orient3d(fr.P, *v0, *v1, scene.vertices[w.v0]),
                o1 = orient3d(fr.P, *v0, *v1, scene.vertices[w.v1]);
      if (o0 * o1 < 0) throw Undecided{};
      o = o0 != 0 ? o0 : o1;
    } else {
      throw Undecided{};
    }
    return det_m * delta * o;
  };
  // Position of point c along segment s (0 at a, 1 at b), along its dominant axis.
  auto param = [&](const Segment& s, int c) {
    const Pt &a = ov.pts[s.a], &b = ov.pts[s.b], &q = ov.pts[c];
    const bool along_x = std::abs(b.x.v - a.x.v) >= std::abs(b.y.v - a.y.v);
    const Ed num = along_x ? q.x - a.x : q.y - a.y, den = along_x ? b.x - a.x : b.y - a.y;
    certain(den);
    return num / den;
  };
  // Point c on the line of segment s: s is split there when c lies inside it.
  auto split_at = [&](size_t si, int c) {
    Segment& s = segs[si];
    if (c == s.a || c == s.b) return;
    const Ed t = param(s, c);
    if (certain(t) <= 0 || certain(t - exact(1)) >= 0) return;
    s.crossings.emplace_back(t, c);
  };
  // Segments on one line (a scene edge split by a vertex of a neighbouring face, edges of
  // touching objects, seen from P) make one edge of the boundary where they follow each other:
  // line classes.
  std::vector<int> line_class(segs.size());
  for (size_t k = 0; k < segs.size(); ++k) line_class[k] = int(k);
  auto find = [&](int k) {
    while (line_class[size_t(k)] != k) k = line_class[size_t(k)] = line_class[size_t(line_class[size_t(k)])];
    return k;
  };
  // Bounding boxes of the segments (rounded outwards): boxes apart, segments apart.
  std::vector<std::array<double, 4>> box(segs.size());
  for (size_t k = 0; k < segs.size(); ++k) {
    const Pt &a = ov.pts[segs[k].a], &b = ov.pts[segs[k].b];
    box[k] = {std::min(lower(a.x), lower(b.x)), std::max(upper(a.x), upper(b.x)), std::min(lower(a.y), lower(b.y)),
              std::max(upper(a.y), upper(b.y))};
  }
  auto box_apart = [&](size_t s, size_t t) {
    const auto &p = box[s], &q = box[t];
    return p[1] < q[0] || q[1] < p[0] || p[3] < q[2] || q[3] < p[2];
  };
  // Three passes over the pairs that may meet: lines first (collinear segments join one class),
  // then endpoints on another segment's line (T-junctions), then proper crossings. Where lines
  // of several segments meet at one point it is one point: crossings are keyed by the pair of
  // line classes, and a T-junction's point is the crossing of its two classes.
  struct Pair {
    int s, t;
    int o1, o2, o3, o4;  // sides of t.a, t.b of s's line; of s.a, s.b of t's line (o3, o4 unset: 2)
  };
  std::vector<Pair> pairs;
  for (size_t si = 0; si < segs.size(); ++si)
    for (size_t ti = si + 1; ti < segs.size(); ++ti) {
      if (box_apart(si, ti)) continue;
      Pair pr{int(si), int(ti), side(si, segs[ti].a), side(si, segs[ti].b), 2, 2};
      if (pr.o1 == 0 && pr.o2 == 0) {  // one line: each is split at the other's endpoints
        pr.o3 = pr.o4 = 0;
        line_class[size_t(find(int(si)))] = find(int(ti));
      } else if (pr.o1 == pr.o2) {
        continue;  // t on one side of s's line
      } else {
        pr.o3 = side(ti, segs[si].a);
        pr.o4 = side(ti, segs[si].b);
        if (pr.o3 != 0 && pr.o3 == pr.o4) continue;
      }
      pairs.push_back(pr);
    }
  std::vector<std::pair<std::pair<int, int>, int>> meets;  // (line classes) -> point
  auto meet = [&](int a, int b) -> int* {
    const std::pair<int, int> key{std::min(find(a), find(b)), std::max(find(a), find(b))};
    for (auto& m : meets)
      if (m.first == key) return &m.second;
    return nullptr;
  };
  for (const Pair& pr : pairs) {
    const int sa = segs[size_t(pr.s)].a, sb = segs[size_t(pr.s)].b, ta = segs[size_t(pr.t)].a,
              tb = segs[size_t(pr.t)].b;
    const bool collinear = pr.o1 == 0 && pr.o2 == 0;
    auto junction = [&](int host, int other, int c) {  // c, an endpoint of `other`, on host's line
      split_at(size_t(host), c);
      if (collinear || c == segs[size_t(host)].a || c == segs[size_t(host)].b) return;
      if (int* m = meet(host, other)) {
        if (*m != c) throw Undecided{};  // two points for one crossing of two lines
      } else {
        const std::pair<int, int> key{std::min(find(host), find(other)), std::max(find(host), find(other))};
        meets.emplace_back(key, c);
      }
    };
    if (pr.o1 == 0) junction(pr.s, pr.t, ta);
    if (pr.o2 == 0) junction(pr.s, pr.t, tb);
    if (pr.o3 == 0) junction(pr.t, pr.s, sa);
    if (pr.o4 == 0) junction(pr.t, pr.s, sb);
  }
  for (const Pair& pr : pairs) {
    if (pr.o1 == 0 || pr.o2 == 0 || pr.o3 == 0 || pr.o4 == 0) continue;
    Segment &s = segs[size_t(pr.s)], &t = segs[size_t(pr.t)];
    if (int* m = meet(pr.s, pr.t)) {  // the lines already meet there (another segment of a class)
      s.crossings.emplace_back(param(s, *m), *m);
      t.crossings.emplace_back(param(t, *m), *m);
      continue;
    }
    const Pt &a = ov.pts[s.a], &b = ov.pts[s.b], &c = ov.pts[t.a], &d = ov.pts[t.b];
    const Ed oc = orient(a, b, c), od = orient(a, b, d), oa = orient(c, d, a), ob = orient(c, d, b);
    // A proper crossing (the parameters need the filtered signs, not only the exact ones).
    if (sign(oc) == 0 || sign(od) == 0 || sign(oa) == 0 || sign(ob) == 0) throw Undecided{};
    const Ed alpha = oa / (oa - ob);
    const Ed beta = oc / (oc - od);
    Pt x{a.x + alpha * (b.x - a.x), a.y + alpha * (b.y - a.y), 0};
    ov.pts.push_back(x);
    const int xi = int(ov.pts.size()) - 1;
    s.crossings.emplace_back(alpha, xi);
    t.crossings.emplace_back(beta, xi);
    meets.emplace_back(std::pair<int, int>{std::min(find(pr.s), find(pr.t)), std::max(find(pr.s), find(pr.t))}, xi);
  }
  // Pieces between consecutive points along each segment; pieces of several segments between the
  // same two points (collinear overlaps) are one piece with all their sources.
  struct RawPiece {
    int lo, hi;  // point indices, lo < hi
    int segment;
    int dir;  // +1: the segment runs lo -> hi
  };
  std::vector<RawPiece> raw;
  for (size_t si = 0; si < segs.size(); ++si) {
    Segment& s = segs[si];
    std::sort(s.crossings.begin(), s.crossings.end(),
              [](const std::pair<Ed, int>& x, const std::pair<Ed, int>& y) { return x.first.v < y.first.v; });
    std::vector<int> chain = {s.a};
    for (size_t k = 0; k < s.crossings.size(); ++k) {
      bool seen = false;
      for (size_t q = 0; q < k; ++q) seen = seen || s.crossings[q].second == s.crossings[k].second;
      if (seen) continue;
      if (chain.size() > 1 && certain(s.crossings[k].first - param(s, chain.back())) <= 0) throw Undecided{};
      chain.push_back(s.crossings[k].second);
    }
    chain.push_back(s.b);
    for (size_t k = 0; k + 1 < chain.size(); ++k) {
      const int p = chain[k], q = chain[k + 1];
      raw.push_back(p < q ? RawPiece{p, q, int(si), 1} : RawPiece{q, p, int(si), -1});
    }
  }
  std::sort(raw.begin(), raw.end(), [](const RawPiece& x, const RawPiece& y) {
    return x.lo != y.lo ? x.lo < y.lo : (x.hi != y.hi ? x.hi < y.hi : x.segment < y.segment);
  });
  // Which pieces bound the visible region (it lies on exactly one side).
  std::vector<BoundaryPiece> pieces;
  const size_t np = ov.polys.size();
  std::vector<Source> srcs;
  for (size_t k0 = 0; k0 < raw.size();) {
    size_t k1 = k0;
    srcs.clear();
    while (k1 < raw.size() && raw[k1].lo == raw[k0].lo && raw[k1].hi == raw[k0].hi) {
      for (const Source& src : segs[size_t(raw[k1].segment)].sources) {
        for (const Source& o : srcs)
          if (o.poly == src.poly) throw Undecided{};  // a polygon along a piece twice
        srcs.push_back(Source{src.poly, src.dir * raw[k1].dir, src.label});
      }
      ++k1;
    }
    const RawPiece rp = raw[k0];
    k0 = k1;
    const Pt &p = ov.pts[rp.lo], &q = ov.pts[rp.hi];
    const Ed half = exact(0.5);
    const Pt m{(p.x + q.x) * half, (p.y + q.y) * half, 0};
    bool vis_left = true, vis_right = true;
    for (size_t r = 0; r < np && (vis_left || vis_right); ++r) {
      const Poly& R = ov.polys[r];
      bool in_left, in_right;
      const Source* own = nullptr;
      for (const Source& src : srcs)
        if (src.poly == int(r)) own = &src;
      if (own) {
        in_left = own->dir * R.sigma > 0;
        in_right = !in_left;
      } else {
        in_left = in_right = inside(ov, R, m);
      }
      if (r == 0) {
        vis_left = in_left;
        vis_right = in_right;
      } else {
        vis_left = vis_left && !in_left;
        vis_right = vis_right && !in_right;
      }
    }
    if (vis_left == vis_right) continue;
    // The label of the best source along it (explicit.h step 4).
    ExplicitLabel label = srcs[0].label;
    for (const Source& src : srcs)
      if (better(src.label, label)) label = src.label;
    if (label.kind == ExplicitLabel::Unknown || label.kind == ExplicitLabel::Cone) throw Undecided{};
    const int cls = find(rp.segment);
    pieces.push_back(vis_left ? BoundaryPiece{rp.lo, rp.hi, cls, label} : BoundaryPiece{rp.hi, rp.lo, cls, label});
  }
  if (pieces.empty()) return inst;  // certainly nothing visible (a union covering the emitter)

  // Loops: one piece leaves each boundary point (else the boundary touches itself: give up).
  std::vector<int> out(ov.pts.size(), -1);
  for (size_t k = 0; k < pieces.size(); ++k) {
    if (out[pieces[k].from] >= 0) throw Undecided{};
    out[pieces[k].from] = int(k);
  }
  std::vector<char> used(pieces.size(), 0);
  struct Loop {
    std::vector<int> pieces;    // the first piece of each edge (leaving its corner)
    std::vector<int> arriving;  // the last piece of the edge before each corner
    Ed area;
  };
  std::vector<Loop> loops;
  for (size_t k0 = 0; k0 < pieces.size(); ++k0) {
    if (used[k0]) continue;
    Loop L;
    for (int k = int(k0); !used[k];) {
      used[k] = 1;
      L.pieces.push_back(k);
      k = out[pieces[k].to];
      if (k < 0) throw Undecided{};  // cannot happen for a closed boundary
    }
    // Consecutive pieces on one line are one edge: keep only the corners (not between two scene
    // edges on one projected line, as the exact path's label_loop).
    std::vector<int> corners;
    const size_t n = L.pieces.size();
    for (size_t k = 0; k < n; ++k)
      if (const BoundaryPiece& a = pieces[L.pieces[(k + n - 1) % n]], &b = pieces[L.pieces[k]];
          a.segment != b.segment && !on_one_projected_line(fr.scene, fr.P, fr.tol, a.label, b.label)) {
        corners.push_back(L.pieces[k]);
        L.arriving.push_back(L.pieces[(k + n - 1) % n]);
      }
    if (corners.size() < 3) throw Undecided{};
    // A piece shorter than the exact path's thr between two edges on one line: the spike or
    // sliver the exact path's label_loop removes (the rounding of coplanar input). Left to it.
    for (size_t k = 0; k < corners.size(); ++k) {
      const size_t k1 = (k + 1) % corners.size();
      const ExplicitLabel &a = pieces[L.arriving[k]].label, &b = pieces[corners[k1]].label;
      if (!(a == b) && !on_one_projected_line(fr.scene, fr.P, fr.tol, a, b)) continue;
      const Pt &p0 = ov.pts[pieces[corners[k]].from], &p1 = ov.pts[pieces[corners[k1]].from];
      if (std::hypot(p1.x.v - p0.x.v, p1.y.v - p0.y.v) <= 2 * thr) throw Undecided{};
    }
    L.pieces = corners;
    const Pt& o = ov.pts[pieces[corners[0]].from];
    for (size_t k = 1; k + 1 < corners.size(); ++k)
      L.area = L.area + orient(o, ov.pts[pieces[corners[k]].from], ov.pts[pieces[corners[k + 1]].from]);
    certain(L.area);
    loops.push_back(std::move(L));
  }
  // Vertices: the corner where piece k-1 (its label at the end) meets piece k.
  const Vec3& nrm = em.normal;
  const int dd = fr.axes.drop;
  auto make_loop = [&](const Loop& L) {
    BpLoop bl;
    const size_t n = L.pieces.size();
    for (size_t k = 0; k < n; ++k) {
      const BoundaryPiece& in = pieces[L.arriving[k]];
      const BoundaryPiece& outp = pieces[L.pieces[k]];
      BpVertex v;
      v.element = element_of(em, in.label, outp.label);
      if (v.element.type == BpElement::Type::EmitterVertex) {
        if (v.element.a < 0) throw Undecided{};
        v.position = em.vertices[v.element.a];
      } else {
        const Pt& q = ov.pts[outp.from];
        v.position[i] = q.x.v;
        v.position[j] = q.y.v;
        v.position[dd] = (fr.e_off - nrm[i] * q.x.v - nrm[j] * q.y.v) / nrm[dd];
      }
      bl.vertices.push_back(v);
    }
    return bl;
  };
  // Holes (clockwise) go to the smallest outer loop containing them.
  std::vector<size_t> outers;
  for (size_t k = 0; k < loops.size(); ++k)
    if (sign(loops[k].area) > 0) outers.push_back(k);
  std::vector<BpPolygon> polys(outers.size());
  for (size_t k = 0; k < outers.size(); ++k) polys[k].outer = make_loop(loops[outers[k]]);
  std::vector<Poly> outer_polys;
  if (outers.size() > 1)
    for (size_t k : outers) {
      Poly R;
      for (int pc : loops[k].pieces) R.pts.push_back(pieces[pc].from);
      outer_polys.push_back(std::move(R));
    }
  for (size_t k = 0; k < loops.size(); ++k) {
    if (sign(loops[k].area) > 0) continue;
    if (outers.empty()) throw Undecided{};
    size_t best = 0;
    if (outers.size() > 1) {
      const Pt& q = ov.pts[pieces[loops[k].pieces[0]].from];
      int found = -1;
      for (size_t o = 0; o < outers.size(); ++o) {
        if (!inside(ov, outer_polys[o], q)) continue;
        if (found >= 0) {
          const int c = certain(loops[outers[o]].area - loops[outers[size_t(found)]].area);
          if (c > 0) continue;
        }
        found = int(o);
      }
      if (found < 0) throw Undecided{};
      best = size_t(found);
    }
    polys[best].holes.push_back(make_loop(loops[k]));
  }
  inst.polygons = std::move(polys);
  return inst;
}

}  // namespace

std::optional<BackprojectionInstance> filtered_backprojection(const FilteredFrame& fr,
                                                              const std::vector<PolygonId>& blockers, long& projected,
                                                              bool& overlay) {
  overlay = false;
  if (!fr.emitter.hole_begin.empty()) return std::nullopt;
  try {
    return run(fr, blockers, projected, overlay);
  } catch (const Undecided&) { return std::nullopt; }
}

}  // namespace penumbra

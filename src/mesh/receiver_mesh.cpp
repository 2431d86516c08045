// Receiver mesh: construction, insertion (§3.1 of Drettakis & Fiume 1994), queries, validation.
// See receiver_mesh.h for the structure and docs/ARCHITECTURE.md for the robustness policy.
#include "mesh/receiver_mesh.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <sstream>
#include <stdexcept>

#include "geometry/predicates.h"

namespace penumbra {

namespace {
// A walk step scans every boundary half-edge of the current face; in faces larger than this
// (e.g. the receiver's big face with many shadow holes) ray shooting through the grid is cheaper.
constexpr int kWalkMaxHalfedges = 96;
// Whether a and b (curves joining the same two vertices) lie within r of each other, judged at
// interior points of each.
bool within_each_other(const Curve& a, const Curve& b, double r) {
  for (int i = 1; i < 8; ++i)
    if (a.distance(b.point_at(i / 8.0), nullptr) > r || b.distance(a.point_at(i / 8.0), nullptr) > r) return false;
  return true;
}
// Whether curve `on` (an edge ending at v) stays within r of `other` from the touching point X to
// v, judged at 8 points of `on` between them: a segment's points between their parameters, an
// arc's the projections onto its conic of the points of the chord X-v. Where two conics
// nearly coincide (two circles 1e-5 apart) they stay within 1e-13 of each other over a stretch
// ~1e-6 long around their tangency, and the touching point computed from different arcs of the
// same two conics moves along it by more than the near-tangent radius (found by fuzz_mesh): a
// touching point whose stretch to a vertex is one curve at the snap distance is that vertex.
// (Points at x between the ends' x were no points of the arc where the stretch turns at a
// vertical tangent: an arc snapped to a vertex 2.9e-13 left of its vertical tangent, the stretch
// rising 6e-6 to it within 5e-12 in x, had every sample at the tangent's y, so insertion took
// the touching point for the vertex and validate(), checking both ways, found the edges
// crossing there: found by fuzz_mesh.)
bool coincide_towards(const Curve& on, const Curve& other, const Vec2& X, const Vec2& v, double r) {
  double u0 = 0, u1 = 0;
  if (on.is_segment()) {
    on.distance(X, &u0);
    on.distance(v, &u1);
  }
  const Conic& q = on.conic();
  for (int i = 1; i <= 8; ++i) {
    Vec2 p = on.is_segment() ? on.point_at(u0 + (u1 - u0) * i / 8.0) : X + (v - X) * (i / 8.0);
    if (on.is_arc()) {
      for (int it = 0; it < 8; ++it) {
        const Vec2 g = q.grad(p);
        const double gg = g.squaredNorm();
        if (!(gg > 0)) return false;
        p -= q.eval(p) / gg * g;
      }
      if (!(on.distance(p, nullptr) <= r)) return false;  // the projection is a point of the arc
    }
    if (!(other.distance(p, nullptr) <= r)) return false;
  }
  return true;
}
// For curves a and b leaving v in the same x-direction: +1 if b lies counter-clockwise of a
// beside v (the sign cross(t_a, t_b) would have), -1 if clockwise, 0 if undecided (not the same
// x-direction, or their y differ by no more than rounding at the sample). Judged at half the
// x-extent of the narrower one.
int side_of_near_tangent(const Vec2& v, const Curve& a, const Curve& b) {
  const double da = a.target().x() - v.x(), db = b.target().x() - v.x();
  if (!(da > 0 && db > 0) && !(da < 0 && db < 0)) return 0;
  const double x = v.x() + 0.5 * (std::abs(da) < std::abs(db) ? da : db);
  // Two arcs: the sign of y_b - y_a there, exactly where the doubles cannot certify it (two
  // conics' y at one x differ by a few ulps near their touching point). An arc and a segment:
  // the segment's y at x is itself rounded, so differences within 1e-12 stay undecided.
  if (a.is_arc() && b.is_arc()) {
    const int s = Curve::compare_y_at_x(b, a, x);
    return s == 0 ? 0 : ((s > 0) == (da > 0) ? 1 : -1);
  }
  const double ya = a.y_at_x(x), yb = b.y_at_x(x);
  if (!(std::abs(ya - yb) > 1e-12 * (std::abs(ya) + std::abs(yb) + std::abs(x - v.x())))) return 0;
  return (yb > ya) == (da > 0) ? 1 : -1;
}
double signed_area(const std::vector<Vec2>& p) {
  double a = 0;
  for (size_t i = 0; i < p.size(); ++i) a += cross2(p[i], p[(i + 1) % p.size()]);
  return 0.5 * a;
}
}  // namespace

// ============================================================ construction
ReceiverMesh::ReceiverMesh(const std::vector<Vec2>& outline, Options opt) : opt_(std::move(opt)) { init(outline); }

ReceiverMesh::ReceiverMesh(const ReceiverFrame& frame, const std::vector<Vec3>& outline, Options opt)
    : frame_(frame), opt_(std::move(opt)) {
  std::vector<Vec2> o;
  for (const Vec3& p : outline) o.push_back(frame.to_2d(p));
  init(o);
}

void ReceiverMesh::init(const std::vector<Vec2>& outline_in) {
  std::vector<Vec2> ol;
  for (const Vec2& p : outline_in)
    if (ol.empty() || p != ol.back()) ol.push_back(p);
  while (ol.size() > 1 && ol.front() == ol.back()) ol.pop_back();
  if (ol.size() < 3) throw std::invalid_argument("ReceiverMesh: outline needs >= 3 distinct vertices");
  if (signed_area(ol) < 0) std::reverse(ol.begin(), ol.end());
  outline_ = ol;
  for (const Vec2& p : ol) box_.extend(p);
  eps_ = opt_.snap_relative * box_.diagonal();
  tan_eps_ = std::max(eps_, 1e-7 * box_.diagonal());
  faces_.push_back(FaceRec());  // 0: unbounded
  faces_.push_back(FaceRec());  // 1: the receiver
  const int inside = new_ccb(1, true), outside = new_ccb(0, false);
  grid_build(16, 16);
  Generator gb;
  gb.type = SurfaceType::PolygonBoundary;
  gb.ids = {opt_.polygon_id, -1, -1};
  const int n = int(ol.size());
  for (int i = 0; i < n; ++i) new_vertex(ol[i]);
  for (int i = 0; i < n; ++i) {
    Generator g = gb;
    g.ids[1] = i;  // outline edge index
    const int e = new_edge(Curve::segment(ol[i], ol[(i + 1) % n]), {g});
    hes_[2 * e].origin = i;
    hes_[2 * e + 1].origin = (i + 1) % n;
    hes_[2 * e].ccb = inside;
    hes_[2 * e + 1].ccb = outside;
    verts_[i].out = 2 * e;
    grid_add(e);
  }
  for (int i = 0; i < n; ++i) {
    link(2 * i, 2 * ((i + 1) % n));          // inside runs CCW
    link(2 * ((i + 1) % n) + 1, 2 * i + 1);  // outside runs CW
  }
  ccbs_[inside].rep = 0;
  ccbs_[inside].size = n;
  ccbs_[outside].rep = 1;
  ccbs_[outside].size = n;
  if (!validate().empty()) throw std::invalid_argument("ReceiverMesh: outline is not a simple polygon: " + validate());
  checked_vertices_ = num_vertices();
  checked_edges_ = num_edges();
  checked_faces_ = num_faces();
}

int ReceiverMesh::new_vertex(const Vec2& p) {
  verts_.push_back(VertexRec{p, -1, {}});
  vert_stamp_.push_back(0);
  return int(verts_.size()) - 1;
}

int ReceiverMesh::new_edge(const Curve& c, const GeneratorList& g) {
  edges_.push_back(EdgeRec{c, g});
  hes_.emplace_back();
  hes_.emplace_back();
  edge_stamp_.push_back(0);
  return int(edges_.size()) - 1;
}

void ReceiverMesh::set_curve(int e, const Curve& c) {
  edges_[e].curve = c;
  edges_[e].iydx = std::numeric_limits<double>::quiet_NaN();
}

int ReceiverMesh::new_ccb(int face, bool outer) {
  CcbRec c;
  c.face = face;
  c.outer = outer;
  ccbs_.push_back(c);
  ccb_stamp_.push_back(0);
  const int id = int(ccbs_.size()) - 1;
  if (outer)
    faces_[face].outer = id;
  else
    add_inner(face, id);
  return id;
}

void ReceiverMesh::add_inner(int face, int ccb) {
  ccbs_[ccb].face = face;
  ccbs_[ccb].slot = int(faces_[face].inner.size());
  faces_[face].inner.push_back(ccb);
}

void ReceiverMesh::remove_inner(int ccb) {
  auto& list = faces_[ccbs_[ccb].face].inner;
  const int s = ccbs_[ccb].slot;
  list[s] = list.back();
  ccbs_[list[s]].slot = s;
  list.pop_back();
  ccbs_[ccb].slot = -1;
}

int ReceiverMesh::new_face(int from) {
  FaceRec f;
  f.cls = faces_[from].cls;
  f.bp = faces_[from].bp;
  faces_.push_back(f);
  return int(faces_.size()) - 1;
}

void ReceiverMesh::add_tag(int v, int tag) {
  if (tag < 0) return;
  auto& t = verts_[v].tags;
  auto it = std::lower_bound(t.begin(), t.end(), tag);
  if (it == t.end() || *it != tag) t.insert(it, tag);
}

// ============================================================ grid (candidate edges)
void ReceiverMesh::grid_build(int nx, int ny) {
  grid_.box = box_.inflated(4 * eps_ + 1e-300);
  grid_.nx = nx;
  grid_.ny = ny;
  grid_.cw = (grid_.box.hi.x() - grid_.box.lo.x()) / nx;
  grid_.ch = (grid_.box.hi.y() - grid_.box.lo.y()) / ny;
  grid_.cells.assign(size_t(nx) * ny, {});
  for (int e = 0; e < int(edges_.size()); ++e) grid_add(e);
}

template <class F>
void ReceiverMesh::grid_visit_box(const Box2& b, F&& fn) const {
  const Grid& g = grid_;
  auto cx = [&](double x) { return std::clamp(int(std::floor((x - g.box.lo.x()) / g.cw)), 0, g.nx - 1); };
  auto cy = [&](double y) { return std::clamp(int(std::floor((y - g.box.lo.y()) / g.ch)), 0, g.ny - 1); };
  const int x0 = cx(b.lo.x()), x1 = cx(b.hi.x()), y0 = cy(b.lo.y()), y1 = cy(b.hi.y());
  for (int iy = y0; iy <= y1; ++iy)
    for (int ix = x0; ix <= x1; ++ix) fn(iy * g.nx + ix);
}

template <class F>
void ReceiverMesh::grid_visit(const Curve& c, double pad, F&& fn) const {
  if (c.is_arc()) {
    grid_visit_box(c.bbox().inflated(pad), fn);
    return;
  }
  // Segments: per row of cells, only the columns the (padded) segment can reach.
  const Grid& g = grid_;
  const Vec2 s = c.source(), t = c.target();
  auto cx = [&](double x) { return std::clamp(int(std::floor((x - g.box.lo.x()) / g.cw)), 0, g.nx - 1); };
  auto cy = [&](double y) { return std::clamp(int(std::floor((y - g.box.lo.y()) / g.ch)), 0, g.ny - 1); };
  const double ylo = std::min(s.y(), t.y()) - pad, yhi = std::max(s.y(), t.y()) + pad;
  const int y0 = cy(ylo), y1 = cy(yhi);
  const double dy = t.y() - s.y(), dx = t.x() - s.x();
  for (int iy = y0; iy <= y1; ++iy) {
    const double ra = std::max(ylo, g.box.lo.y() + iy * g.ch), rb = std::min(yhi, g.box.lo.y() + (iy + 1) * g.ch);
    double xa, xb;
    if (std::abs(dy) <= 1e-300 || y0 == y1) {
      xa = std::min(s.x(), t.x());
      xb = std::max(s.x(), t.x());
    } else {
      const double ua = std::clamp((ra - pad - s.y()) / dy, 0.0, 1.0),
                   ub = std::clamp((rb + pad - s.y()) / dy, 0.0, 1.0);
      xa = std::min(s.x() + ua * dx, s.x() + ub * dx);
      xb = std::max(s.x() + ua * dx, s.x() + ub * dx);
    }
    const double slack = pad + 1e-12 * (std::abs(dx) + g.cw);
    const int x0 = cx(xa - slack), x1 = cx(xb + slack);
    for (int ix = x0; ix <= x1; ++ix) fn(iy * g.nx + ix);
  }
}

void ReceiverMesh::grid_add(int e) {
  grid_visit(edges_[e].curve, 2 * eps_, [&](int cell) { grid_.cells[cell].push_back(e); });
}

// Read-only: an edge in several cells the curve touches is listed once per cell (the queries
// that need each edge once sort or stamp the list), so concurrent queries share nothing.
void ReceiverMesh::grid_edges_near(const Curve& c, double pad, std::vector<int>& out) const {
  grid_visit(c, pad, [&](int cell) { out.insert(out.end(), grid_.cells[cell].begin(), grid_.cells[cell].end()); });
}

void ReceiverMesh::edges_near(const Curve& c, double pad, std::vector<int>& out) {
  const int st = ++stamp_;
  grid_visit(c, pad, [&](int cell) {
    for (int e : grid_.cells[cell])
      if (edge_stamp_[e] != st) {
        edge_stamp_[e] = st;
        out.push_back(e);
      }
  });
}

// ============================================================ directions around a vertex
ReceiverMesh::DirKey ReceiverMesh::dir_key(const Curve& c) const {
  DirKey k;
  k.seg = c.is_segment();
  k.other = c.target();
  k.t = c.tangent_out(true);
  k.curv = c.curvature_out(true);
  k.c = c;
  return k;
}

ReceiverMesh::DirKey ReceiverMesh::dir_key(int h) const {
  const EdgeRec& e = edges_[h >> 1];
  DirKey k;
  const bool fwd = (h & 1) == 0;
  k.seg = e.curve.is_segment();
  k.other = fwd ? e.curve.target() : e.curve.source();
  k.t = e.curve.tangent_out(fwd);
  k.curv = e.curve.curvature_out(fwd);
  k.c = fwd ? e.curve : e.curve.reversed();
  return k;
}

// Order of two directions leaving v, counter-clockwise from +x (or from -y if from_down).
// -1: a first, +1: b first, 0: same direction (and same curvature). Exact for two segments.
int ReceiverMesh::compare_dirs(const Vec2& v, const DirKey& a, const DirKey& b, bool from_down) const {
  auto rot = [&](const Vec2& p) { return from_down ? Vec2(-p.y(), p.x()) : p; };  // -y -> +x
  auto half = [&](const DirKey& k) {
    if (k.seg) return direction_half(rot(v), rot(k.other));
    // Seen from -y the half boundary is the vertical through v, and an arc, x-monotone, lies on
    // the side it travels to: exact, whatever the rounding of a vertical tangent there (two
    // ellipses leaving one vertical-tangent vertex upwards, one tangent tilted right by 1e-11
    // and one not, fell in different halves: a cycle judged clockwise, found by fuzz_mesh).
    if (from_down) return k.other.x() > v.x() ? 0 : 1;
    // Arc tangents are computed in floating point: within 1e-12 of the half boundary they are
    // on it, and the arc then lies on the side of it its far end does (a conic arc is convex:
    // it stays on one side of its tangent line).
    const Vec2 t = rot(k.t);
    if (std::abs(t.y()) <= 1e-12) {
      const double side = k.other.y() - v.y();
      if (side != 0) return side > 0 ? 0 : 1;
      return t.x() > 0 ? 0 : 1;
    }
    return t.y() > 0 ? 0 : 1;
  };
  const int ha = half(a), hb = half(b);
  if (ha != hb) return ha < hb ? -1 : 1;
  if (a.seg && b.seg) {
    const int o = orient2d(v, a.other, b.other);
    return o > 0 ? -1 : (o < 0 ? 1 : 0);
  }
  // Curves leaving v in the same x-direction are ordered by where they run, not by their
  // tangents at v: edges leaving v do not cross, so the sign of y_a - y_b at an x both reach
  // decides (CGAL's compare_y_at_x_right); the tangents only where that sign is rounding. Beyond
  // the near-tangent range this holds for two arcs; a segment keeps its tangent order there, as
  // a walk's query direction (a segment, walk_face) may cross the edges at its start vertex. The
  // tangents at v agree with where the curves run only to the error of the vertex's position on
  // each conic (up to the near-tangent snap radius times the curvature): two crossings 2.7e-8
  // apart merged into one touching vertex left a circle's piece ordered on the wrong side of an
  // ellipse, and a circle touching a sharp hyperbola (curvature radius 2e-10) 7e-13 below its
  // vertical tangent, snapped to that vertex, left it at 3e-3 from the hyperbola's vertical
  // tangent there but below the hyperbola everywhere to its right ("edge ends lie in different
  // faces", "CCB is outer but clockwise", found by fuzz_mesh).
  const double cr = cross2(a.t, b.t);
  // Opposite tangents in one half lie at its two ends (e.g. an arc tangent to the half boundary
  // on its side, see half()): the one at the half's start (+x for half 0, -x for half 1, after
  // rot) is first.
  if (std::abs(cr) < 1e-3 && a.t.dot(b.t) < 0) return (rot(a.t).x() > rot(b.t).x()) == (ha == 0) ? -1 : 1;
  if (std::abs(cr) < 1e-3 || (!a.seg && !b.seg))
    if (const int s = side_of_near_tangent(v, a.c, b.c)) return s > 0 ? -1 : 1;
  if (std::abs(cr) > 1e-12) return cr > 0 ? -1 : 1;
  if (a.curv < b.curv) return -1;
  if (a.curv > b.curv) return 1;
  return 0;
}

// The half-edge x into v after which a new half-edge leaving v in direction d is linked:
// d lies in the sector of face(x), between next(x) (clockwise side) and twin(x).
int ReceiverMesh::find_pred(int v, const DirKey& d) const {
  const Vec2& p = verts_[v].p;
  const int o0 = verts_[v].out;
  int best_after = -1, best_min = -1;
  DirKey k_after, k_min;
  int o = o0;
  do {
    const DirKey k = dir_key(o);
    if (compare_dirs(p, d, k, false) < 0) {
      if (best_after < 0 || compare_dirs(p, k, k_after, false) < 0) {
        best_after = o;
        k_after = k;
      }
    }
    if (best_min < 0 || compare_dirs(p, k, k_min, false) < 0) {
      best_min = o;
      k_min = k;
    }
    o = hes_[o ^ 1].next;  // clockwise neighbour
  } while (o != o0);
  const int a = best_after >= 0 ? best_after : best_min;
  return a ^ 1;
}

// Orientation of a boundary cycle by its lexicographically smallest vertex: the cycle is an
// inner (clockwise) boundary iff at that vertex its face sector contains the direction -x.
bool ReceiverMesh::cycle_is_ccw(int h0) const {
  int vmin = -1;
  int h = h0;
  do {
    const int v = hes_[h].origin;
    if (vmin < 0 || compare_xy(verts_[v].p, verts_[vmin].p) < 0) vmin = v;
    h = hes_[h].next;
  } while (h != h0);
  const Vec2& p = verts_[vmin].p;
  h = h0;
  do {
    if (hes_[h ^ 1].origin == vmin) {  // h enters vmin
      const int out = hes_[h].next;
      if (out == (h ^ 1)) return false;
      // sector from `out` counter-clockwise to twin(h): contains -x iff it wraps.
      if (compare_dirs(p, dir_key(out), dir_key(h ^ 1), true) > 0) return false;
    }
    h = hes_[h].next;
  } while (h != h0);
  return true;
}

// Winding number of the cycle through h_start around p (vertical ray upwards from p).
int ReceiverMesh::winding(int h_start, const Vec2& p) const {
  int w = 0;
  int h = h_start;
  do {
    const Curve& c = edges_[h >> 1].curve;
    const double x0 = c.xmin(), x1 = c.xmax();
    if (x0 <= p.x() && p.x() < x1) {
      bool above;
      if (c.is_segment()) {
        const Vec2& l = c.source().x() < c.target().x() ? c.source() : c.target();
        const Vec2& r = c.source().x() < c.target().x() ? c.target() : c.source();
        above = orient2d(l, r, p) < 0;
      } else {
        above = c.compare_y_at_x(p.x(), p.y()) > 0;
      }
      if (above) {
        const bool fwd = (h & 1) == 0;
        const bool west = fwd ? c.target().x() < c.source().x() : c.source().x() < c.target().x();
        w += west ? 1 : -1;
      }
    }
    h = hes_[h].next;
  } while (h != h_start);
  return w;
}

bool ReceiverMesh::point_in_face(int f, const Vec2& p, int max_halfedges) const {
  const FaceRec& F = faces_[f];
  int total = F.outer >= 0 ? ccbs_[F.outer].size : 0;
  for (int c : F.inner) total += ccbs_[c].size;
  if (total > max_halfedges) throw std::length_error("face too large");
  if (F.outer >= 0 && winding(ccbs_[F.outer].rep, p) == 0) return false;
  for (int c : F.inner)
    if (winding(ccbs_[c].rep, p) != 0) return false;
  return true;
}

bool ReceiverMesh::inside_or_on_outline(const Vec2& p) const {
  const int n = int(outline_.size());
  int w = 0;
  for (int i = 0; i < n; ++i) {
    const Vec2 &a = outline_[i], &b = outline_[(i + 1) % n];
    if (Curve::segment(a, b).distance(p, nullptr) <= eps_) return true;
    if (a.y() <= p.y()) {
      if (b.y() > p.y() && orient2d(a, b, p) > 0) ++w;
    } else if (b.y() <= p.y() && orient2d(a, b, p) < 0) {
      --w;
    }
  }
  return w != 0;
}

// ============================================================ topology operations
// Split edge e at x (a point on it, away from its ends): e keeps the source part, the new edge
// the target part; both keep e's generator list (the copy half of the one mechanism).
int ReceiverMesh::split_edge(int e, const Vec2& x) {
  ++stats_.edge_splits;
  const int w = new_vertex(x);
  const Curve c = edges_[e].curve;
  const GeneratorList g = edges_[e].gens;
  const int e2 = new_edge(c.sub(x, c.target()), g);
  set_curve(e, c.sub(c.source(), x));
  touched_edges_.push_back(e);
  const int h = 2 * e, tw = 2 * e + 1, h2 = 2 * e2, t2 = 2 * e2 + 1;
  const int t = hes_[tw].origin;
  const int hn = hes_[h].next, tp = hes_[tw].prev;
  hes_[h2].origin = w;
  hes_[t2].origin = t;
  hes_[tw].origin = w;
  hes_[h2].ccb = hes_[h].ccb;
  hes_[t2].ccb = hes_[tw].ccb;
  ccbs_[hes_[h].ccb].size++;
  ccbs_[hes_[tw].ccb].size++;
  link(h2, hn == tw ? t2 : hn);
  link(tp == h ? h2 : tp, t2);
  link(h, h2);
  link(t2, tw);
  if (verts_[t].out == tw) verts_[t].out = t2;
  verts_[w].out = h2;
  for (const Generator& gg : g) add_tag(w, gg.surface);
  grid_add(e2);
  return w;
}

// Insert edge u -> v along c (c runs from u to v). Returns the half-edge u -> v.
int ReceiverMesh::insert_edge(int u, int v, const Curve& c, const GeneratorList& g, int lonely_face) {
  const bool uh = verts_[u].out >= 0, vh = verts_[v].out >= 0;
  int x = -1, x2 = -1;
  if (uh) x = find_pred(u, dir_key(c));
  if (vh) x2 = find_pred(v, dir_key(c.reversed()));
  const int e = new_edge(c, g);
  const int h = 2 * e, t = 2 * e + 1;
  hes_[h].origin = u;
  hes_[t].origin = v;
  if (!uh && !vh) {
    const int cc = new_ccb(lonely_face, false);
    link(h, t);
    link(t, h);
    hes_[h].ccb = hes_[t].ccb = cc;
    ccbs_[cc].rep = h;
    ccbs_[cc].size = 2;
  } else if (uh && !vh) {
    const int b = hes_[x].next;
    link(x, h);
    link(h, t);
    link(t, b);
    hes_[h].ccb = hes_[t].ccb = hes_[x].ccb;
    ccbs_[hes_[x].ccb].size += 2;
  } else if (!uh && vh) {
    const int b2 = hes_[x2].next;
    link(x2, t);
    link(t, h);
    link(h, b2);
    hes_[h].ccb = hes_[t].ccb = hes_[x2].ccb;
    ccbs_[hes_[x2].ccb].size += 2;
  } else {
    const int cx = hes_[x].ccb, cx2 = hes_[x2].ccb;
    if (ccbs_[cx].face != ccbs_[cx2].face) {
      std::ostringstream os;
      os << "ReceiverMesh::insert: edge ends lie in different faces (" << ccbs_[cx].face << " vs " << ccbs_[cx2].face
         << ") at (" << verts_[u].p.transpose() << ") -> (" << verts_[v].p.transpose() << ")";
      throw std::logic_error(os.str());
    }
    const int b = hes_[x].next, b2 = hes_[x2].next;
    link(x, h);
    link(h, b2);
    link(x2, t);
    link(t, b);
    if (cx != cx2) {
      ++stats_.ccb_merges;
      int keep = cx, drop = cx2, from = b2, to = x2;
      const bool swap = ccbs_[cx2].outer || (!ccbs_[cx].outer && ccbs_[cx2].size > ccbs_[cx].size);
      if (swap) {
        keep = cx2;
        drop = cx;
        from = b;
        to = x;
      }
      for (int k = from;; k = hes_[k].next) {
        hes_[k].ccb = keep;
        if (k == to) break;
      }
      hes_[h].ccb = hes_[t].ccb = keep;
      ccbs_[keep].size += ccbs_[drop].size + 2;
      remove_inner(drop);
      ccbs_[drop].alive = false;
      ccbs_[drop].size = 0;
    } else {
      hes_[h].ccb = hes_[t].ccb = cx;
      ccbs_[cx].size += 2;
      after_cycle_split(cx, h, t);
    }
  }
  if (!uh) verts_[u].out = h;
  if (!vh) verts_[v].out = t;
  grid_add(e);
  return h;
}

// A new edge closed a chain: the cycle of old_ccb became two cycles, through a and through b.
// One of them bounds a new face; holes of the old face that it encloses move there.
void ReceiverMesh::after_cycle_split(int old_ccb, int a, int b) {
  ++stats_.face_splits;
  // Interleaved walk: the shorter cycle costs O(its length).
  int pa = a, pb = b, na = 0, nb = 0;
  int small = -1;
  while (true) {
    pa = hes_[pa].next;
    ++na;
    if (pa == a) {
      small = a;
      break;
    }
    pb = hes_[pb].next;
    ++nb;
    if (pb == b) {
      small = b;
      break;
    }
  }
  const int nsmall = small == a ? na : nb;
  const int large = small == a ? b : a;
  const int nlarge = ccbs_[old_ccb].size - nsmall;
  const int f = ccbs_[old_ccb].face;
  int newcyc, keepcyc, nnew;
  if (ccbs_[old_ccb].outer || cycle_is_ccw(small)) {
    newcyc = small;
    keepcyc = large;
    nnew = nsmall;
  } else {
    newcyc = large;
    keepcyc = small;
    nnew = nlarge;
  }
  const int nf = new_face(f);
  const int nc = new_ccb(nf, true);
  Box2 nbox;
  int k = newcyc;
  do {
    hes_[k].ccb = nc;
    nbox.extend(verts_[hes_[k].origin].p);
    k = hes_[k].next;
  } while (k != newcyc);
  ccbs_[nc].rep = newcyc;
  ccbs_[nc].size = nnew;
  ccbs_[old_ccb].rep = keepcyc;
  ccbs_[old_ccb].size -= nnew;
  // Holes of f inside the new face. Few holes: test all; many: only those near the new face.
  std::vector<int> cand;
  if (faces_[f].inner.size() <= 16) {
    cand = faces_[f].inner;
  } else {
    const int st = ++stamp_;
    Box2 bb = nbox;
    for (int hh = newcyc;;) {  // arcs may bulge beyond the vertices
      bb.extend(edges_[hh >> 1].curve.bbox().lo);
      bb.extend(edges_[hh >> 1].curve.bbox().hi);
      hh = hes_[hh].next;
      if (hh == newcyc) break;
    }
    grid_visit_box(bb, [&](int cell) {
      for (int e : grid_.cells[cell])
        for (int hh : {2 * e, 2 * e + 1}) {
          const int c = hes_[hh].ccb;
          if (ccb_stamp_[c] != st && ccbs_[c].alive && !ccbs_[c].outer && ccbs_[c].face == f) {
            ccb_stamp_[c] = st;
            cand.push_back(c);
          }
        }
    });
  }
  for (int c : cand) {
    if (c == old_ccb || !ccbs_[c].alive || ccbs_[c].outer || ccbs_[c].face != f) continue;
    const Vec2& p = verts_[hes_[ccbs_[c].rep].origin].p;
    if (p.x() < nbox.lo.x() - eps_ && p.x() < nbox.lo.x()) {
      // quick reject only when clearly outside the vertex box and the face has no arcs
    }
    if (winding(newcyc, p) != 0) {
      remove_inner(c);
      add_inner(nf, c);
    }
  }
  if (opt_.on_face_split) opt_.on_face_split(FaceHandle(f), FaceHandle(nf));
}

// ============================================================ point location
namespace {
// Whether segment a lies below segment b over their common x-range, exactly: mesh edges do not
// cross, so one end of either inside the other's x-range and off its line decides it (CGAL's
// compare_y_at_x on non-intersecting x-monotone curves). +1: a below b, -1: above, 0: no end
// decides (overlapping supports). Comparing the two y values at the query's x in doubles instead
// chose the wrong edge of two that diverge from a shared vertex by less than an ulp of y there
// (a 1e-6 sliver 300 from the origin, found by fuzz_mesh).
int segment_below(const Curve& a, const Curve& b) {
  auto left = [](const Curve& c) { return c.source().x() < c.target().x() ? c.source() : c.target(); };
  auto right = [](const Curve& c) { return c.source().x() < c.target().x() ? c.target() : c.source(); };
  const Vec2 al = left(a), ar = right(a), bl = left(b), br = right(b);
  for (const Vec2& q : {al, ar})
    if (q.x() >= bl.x() && q.x() <= br.x())
      if (const int o = orient2d(bl, br, q)) return o < 0 ? 1 : -1;
  for (const Vec2& q : {bl, br})
    if (q.x() >= al.x() && q.x() <= ar.x())
      if (const int o = orient2d(al, ar, q)) return o > 0 ? 1 : -1;
  return 0;
}
}  // namespace

// Vertical ray shooting: the face below the lowest edge above p (at x + 0, i.e. edges whose
// half-open x-range [xmin, xmax) contains p.x). Points outside every edge are unbounded.
int ReceiverMesh::ray_shoot_face(const Vec2& p) const {
  const Grid& g = grid_;
  if (p.x() < g.box.lo.x() || p.x() >= g.box.hi.x() || p.y() >= g.box.hi.y()) return 0;
  const int ix = std::clamp(int(std::floor((p.x() - g.box.lo.x()) / g.cw)), 0, g.nx - 1);
  int iy = std::clamp(int(std::floor((p.y() - g.box.lo.y()) / g.ch)), 0, g.ny - 1);
  // The end vertex edges a and b share that is nearest to p in x (-1: none).
  auto shared_end_near = [&](int a, int b) {
    int w = -1;
    for (int i : {2 * a, 2 * a + 1})
      for (int j : {2 * b, 2 * b + 1})
        if (hes_[i].origin == hes_[j].origin &&
            (w < 0 || std::abs(verts_[hes_[i].origin].p.x() - p.x()) < std::abs(verts_[w].p.x() - p.x())))
          w = hes_[i].origin;
    return w;
  };
  int best = -1;
  double by = 0;
  for (; iy < g.ny; ++iy) {
    for (int e : g.cells[iy * g.nx + ix]) {
      const Curve& c = edges_[e].curve;
      if (!(c.xmin() <= p.x() && p.x() < c.xmax())) continue;
      bool above;
      if (c.is_segment()) {
        const Vec2& l = c.source().x() < c.target().x() ? c.source() : c.target();
        const Vec2& r = c.source().x() < c.target().x() ? c.target() : c.source();
        above = orient2d(l, r, p) < 0;
      } else {
        above = c.compare_y_at_x(p.x(), p.y()) > 0;
      }
      if (!above) continue;
      const double y = c.y_at_x(p.x());
      if (best < 0) {
        best = e;
        by = y;
        continue;
      }
      if (e == best) continue;
      bool lower;
      const int below = c.is_segment() && edges_[best].curve.is_segment() ? segment_below(c, edges_[best].curve) : 0;
      if (below != 0) {
        lower = below > 0;
      } else if (std::abs(y - by) > eps_) {
        lower = y < by;
      } else if (const int w = shared_end_near(e, best); w >= 0) {
        // Both pass a vertex w they share, at p.x up to the snap distance: which is lower beside
        // w on p's side is the angular order at w (as the mesh links them), not their rounded y
        // (an arc's y near its end is only known to ~1e-12 of its coordinates, and a point
        // 2e-12 left of an arc's end below it located in the face above, found by fuzz_mesh).
        const int ha = hes_[2 * e].origin == w ? 2 * e : 2 * e + 1;
        const int hb = hes_[2 * best].origin == w ? 2 * best : 2 * best + 1;
        const Vec2& pw = verts_[w].p;
        // Leaving w to the right (w left of p) the lower comes first counter-clockwise from -y;
        // leaving to the left, last counter-clockwise from +x.
        const int o = pw.x() <= p.x() ? compare_dirs(pw, dir_key(ha), dir_key(hb), true)
                                      : -compare_dirs(pw, dir_key(ha), dir_key(hb), false);
        lower = o != 0 ? o < 0 : y < by;
      } else {
        // Same point above p (a shared vertex at p.x): compare leaving to the right.
        const Curve& cb = edges_[best].curve;
        const bool fa = c.source().x() < c.target().x(), fb = cb.source().x() < cb.target().x();
        const Vec2 ta = c.tangent_out(fa), tb = cb.tangent_out(fb);
        const double cr = cross2(ta, tb);
        if (c.is_segment() && cb.is_segment()) {
          const Vec2& la = fa ? c.source() : c.target();
          const Vec2& ra = fa ? c.target() : c.source();
          const Vec2& lb = fb ? cb.source() : cb.target();
          const Vec2& rb = fb ? cb.target() : cb.source();
          if (la == lb)
            lower = orient2d(la, ra, rb) > 0;
          else
            lower = y < by;
        } else if (std::abs(cr) > 1e-12) {
          lower = cr > 0;
        } else {
          lower = c.curvature_out(fa) < cb.curvature_out(fb);
        }
      }
      if (lower) {
        best = e;
        by = y;
      }
    }
    const double top = g.box.lo.y() + (iy + 1) * g.ch;
    if (best >= 0 && by <= top) break;
  }
  if (best < 0) return 0;
  const Curve& c = edges_[best].curve;
  const int west = c.source().x() > c.target().x() ? 2 * best : 2 * best + 1;
  return ccbs_[hes_[west].ccb].face;
}

LocateResult ReceiverMesh::locate(const Vec2& p, FaceHandle hint_face) const {
  LocateScratch scratch;
  return locate(p, hint_face, scratch);
}

LocateResult ReceiverMesh::locate(const Vec2& p, FaceHandle hint_face, LocateScratch& scratch) const {
  LocateResult r;
  // On a vertex or an edge (within the snap tolerance)? An edge listed twice (it lies in two
  // of the cells around p) is tested twice: cheaper than deduplicating the few candidates.
  std::vector<int>& near = scratch.edges;
  near.clear();
  grid_edges_near(Curve::segment(p, p), eps_, near);
  double best = eps_;
  int best_e = -1;
  for (int e : near) {
    for (int h : {2 * e, 2 * e + 1}) {
      const int v = hes_[h].origin;
      if ((verts_[v].p - p).norm() <= eps_) {
        r.kind = LocateResult::Kind::Vertex;
        r.vertex = VertexHandle(v);
        return r;
      }
    }
    const double d = edges_[e].curve.distance(p, nullptr);
    if (d <= best) {
      best = d;
      best_e = e;
    }
  }
  if (best_e >= 0) {
    r.kind = LocateResult::Kind::Edge;
    r.halfedge = HalfedgeHandle(2 * best_e);
    return r;
  }
  r.kind = LocateResult::Kind::Face;
  if (hint_face.valid() && hint_face.i != 0 && hint_face.i < int(faces_.size())) {
    try {
      if (point_in_face(hint_face.i, p, 512)) {
        r.face = hint_face;
        return r;
      }
    } catch (const std::length_error&) {}
  }
  r.face = FaceHandle(ray_shoot_face(p));
  return r;
}

// Walk from vertex start toward q along the connecting segment, crossing edges (§3.1).
// Returns -1 when the walk meets a degeneracy or a face too large to scan (caller falls back).
int ReceiverMesh::walk_face(const Vec2& q, int start, int* steps) const {
  const Vec2 p0 = verts_[start].p;
  if ((q - p0).norm() <= eps_) return -1;
  const Curve s = Curve::segment(p0, q);
  // Hits within the snap radius of the start are the edges through the start vertex itself
  // (their shared end point, ua ~ 1e-17 after rounding), not crossings: taking one walked into
  // the wrong face (found by fuzz_mesh).
  const double u_start = eps_ / (q - p0).norm(), u_again = tan_eps_ / (q - p0).norm();
  int f = ccbs_[hes_[find_pred(start, dir_key(s))].ccb].face;
  double u_from = 0;
  int crossed = -1;
  std::vector<CurveHit> hits;
  for (int step = 0; step < 32; ++step) {
    ++*steps;
    const FaceRec& F = faces_[f];
    int total = F.outer >= 0 ? ccbs_[F.outer].size : 0;
    for (int c : F.inner) total += ccbs_[c].size;
    if (total > kWalkMaxHalfedges || f == 0) return -1;
    double bu = 2;
    int bh = -1;
    auto scan = [&](int h0) -> bool {
      int h = h0;
      do {
        const int e = h >> 1;
        const int v = hes_[h].origin;
        double u;
        if (v != start && s.distance(verts_[v].p, &u) <= eps_ && u > u_from) return false;  // through a vertex
        // The edge just crossed is crossed again only if it is an arc (a segment meets the walk
        // once: a second hit would be rounding), and then further along than the snap radius
        // (skipping it altogether left walks inside a bulging arc's lens: found by fuzz_mesh).
        const bool again = e == crossed;
        if (!again || edges_[e].curve.is_arc()) {
          hits.clear();
          intersect(s, edges_[e].curve, CurveFrame::of(box_), hits);
          for (const auto& hit : hits)
            if (hit.ua > std::max(u_start, u_from + (again ? u_again : 0.0)) && hit.ua < bu) {
              bu = hit.ua;
              bh = h;
            }
        }
        h = hes_[h].next;
      } while (h != h0);
      return true;
    };
    if (F.outer >= 0 && !scan(ccbs_[F.outer].rep)) return -1;
    for (int c : F.inner)
      if (!scan(ccbs_[c].rep)) return -1;
    if (bh < 0) return f;
    crossed = bh >> 1;
    u_from = bu;
    f = ccbs_[hes_[bh ^ 1].ccb].face;
  }
  return -1;
}

int ReceiverMesh::locate_lonely_face(const Vec2& q, const InsertHint& hint) {
  ++stats_.lonely_locates;
  if (hint.last.valid() && hint.last.i < int(hes_.size())) {
    int steps = 0;
    const int f = walk_face(q, hes_[hint.last.i ^ 1].origin, &steps);
    stats_.walk_steps += steps;
    if (f >= 0) {
      ++stats_.walks;
      return f;
    }
  }
  ++stats_.point_locations;
  return ray_shoot_face(q);
}

// ============================================================ insertion
InsertResult ReceiverMesh::insert(const Curve& c_in, const Generator& g, const InsertHint& hint) {
  ++stats_.insertions;
  InsertResult res;
  res.hint = InsertHint{hint.last, {}, {}};
  Curve c = c_in;
  if (hint.join_source.valid() || hint.join_target.valid()) {
    const double tol = opt_.join_relative * box_.diagonal();
    Vec2 s = c.source(), t = c.target();
    for (int end = 0; end < 2; ++end) {
      const VertexHandle v = end ? hint.join_target : hint.join_source;
      if (!v.valid()) continue;
      Vec2& p = end ? t : s;
      if (v.i >= int(verts_.size()) || (verts_[v.i].p - p).norm() > tol)
        throw std::invalid_argument("ReceiverMesh::insert: join vertex is not at the curve's end point");
      p = verts_[v.i].p;
    }
    c = c.sub(s, t);
  }
  // An arc narrower in x than the snap distance lies within it of its chord (it is a graph over
  // that x-range), and there its tangent and x-parameterisation are ill-conditioned: it is
  // inserted as the chord, with the segments' snap rounding and exact crossings (a steep EEE
  // arc 3e-8 long and 1.4e-9 wide among vertices 1e-8 apart was linked into the wrong face,
  // builtin:office-10).
  if (c.is_arc() && std::abs(c.target().x() - c.source().x()) <= eps_) c = Curve::segment(c.source(), c.target());
  if ((c.target() - c.source()).norm() <= eps_ ||
      !std::isfinite(c.source().x() + c.source().y() + c.target().x() + c.target().y()))
    return res;
  // The hint's end vertex, read before this insertion splits anything.
  const int hint_vertex = hint.last.valid() && hint.last.i < int(hes_.size()) ? hes_[hint.last.i ^ 1].origin : -1;
  if (!c.bbox().overlaps(box_.inflated(eps_))) {
    ++stats_.clipped_pieces;
    return res;
  }
  if (edges_.size() > 4 * grid_.cells.size() && grid_.nx < 1024) grid_build(grid_.nx * 2, grid_.ny * 2);

  // The stages (§3.1): where c meets the mesh, which of its pieces lie in the receiver, the
  // vertices at their ends, then each piece merged or linked in.
  std::vector<CurveEvent> events = events_along(c);
  if (events.size() < 2) return res;
  const std::vector<char> keep = clip(c, events);
  split(events, keep);
  place(c, g, events, keep, hint, hint_vertex, res);
  stats_.faces_crossed += res.faces_crossed;
  last_hint_ = res.hint;
  if (opt_.validate_each_insert) {
    const std::string err = validate();
    if (!err.empty()) throw std::logic_error("ReceiverMesh::insert left an invalid mesh: " + err);
  }
  return res;
}

// Stage 1 of insert: where c meets the mesh, in order along c — existing vertices within the
// snap distance, crossings of edges (to split), its two end points (a vertex, a T-junction on an
// edge, or free) — with events at one point merged (vertex > split > free).
std::vector<ReceiverMesh::CurveEvent> ReceiverMesh::events_along(const Curve& c) {
  std::vector<CurveEvent> ev;
  std::vector<int> cand;
  edges_near(c, 2 * eps_, cand);
  const Box2 cbox = c.bbox().inflated(eps_);
  auto in_box = [](const Box2& b, const Vec2& p) {
    return p.x() >= b.lo.x() && p.x() <= b.hi.x() && p.y() >= b.lo.y() && p.y() <= b.hi.y();
  };
  // An arc is not routed through a vertex near it that an edge separates from it (the edge
  // passes between the vertex and the arc's nearest point, within the snap distance of both): the
  // piece to the snapped vertex would have to cross that edge inside the jog from the conic to
  // the vertex, where no crossing of the conic lies. (A T-junction 3.3e-10 along one of two
  // segments that leave a vertex 0.02 rad apart lay 7.5e-12 beyond the other; an arc ending at
  // that vertex from below both, snapped through the T-junction, ran from below the lower
  // segment to above it uncrossed: builtin:2desks-2chairs moved by 1e4 of its sizes, "edge ends
  // lie in different faces".) Segments are routed instead, and their pieces' crossings found.
  std::vector<CurveHit> jog_hits;
  auto separated = [&](int v, double u) {
    const Vec2 P = c.point_at(u);
    if (P == verts_[v].p) return false;
    const Curve jog = Curve::segment(P, verts_[v].p);
    for (int e : cand) {
      if (hes_[2 * e].origin == v || hes_[2 * e + 1].origin == v) continue;
      jog_hits.clear();
      intersect(jog, edges_[e].curve, CurveFrame::of(box_), jog_hits);
      if (!jog_hits.empty()) return true;
    }
    return false;
  };
  const int vst = ++stamp_;
  for (int e : cand)
    for (int h : {2 * e, 2 * e + 1}) {
      const int v = hes_[h].origin;
      if (vert_stamp_[v] == vst) continue;
      vert_stamp_[v] = vst;
      if (!in_box(cbox, verts_[v].p)) continue;
      double u;
      if (!(c.distance(verts_[v].p, &u) <= eps_)) continue;
      if (c.is_arc() && (verts_[v].p - c.source()).norm() > eps_ && (verts_[v].p - c.target()).norm() > eps_ &&
          separated(v, u))
        continue;
      ev.push_back({u, v, -1, verts_[v].p, 0});
    }
  auto near_vertex_event = [&](const Vec2& p) {
    for (const CurveEvent& x : ev)
      if (x.rank == 0 && (x.p - p).norm() <= eps_) return true;
    return false;
  };
  for (int end = 0; end < 2; ++end) {
    const Vec2 P = end ? c.target() : c.source();
    if (near_vertex_event(P)) continue;
    int be = -1;
    double bd = eps_, bu = 0;
    for (int e : cand) {
      const Curve& ec = edges_[e].curve;
      if (ec.is_segment() &&
          !in_box(Box2{ec.source().cwiseMin(ec.target()), ec.source().cwiseMax(ec.target())}.inflated(eps_), P))
        continue;
      double ue;
      const double d = ec.distance(P, &ue);
      if (d <= bd) {
        bd = d;
        be = e;
        bu = ue;
      }
    }
    // A T-junction moves the new curve's end onto the edge, never the edge onto the end: a
    // split at P itself bent the edge by up to the snap distance (an outline edge so bent took
    // 1e-5 of a sliver receiver's area, found by fuzz_mesh), and a bent edge may sweep across a
    // vertex near it. The curve's own end moves by the same distance a vertex snap moves it.
    ev.push_back({double(end), -1, be, be >= 0 ? edges_[be].curve.point_at(bu) : P, be >= 0 ? 1 : 2});
  }
  // A segment is routed through every vertex within the snap distance of it (snap rounding, as
  // in Hobby's and CGAL's Snap_rounding_2: a vertex near the curve is on it), and that until no
  // vertex is within the snap distance of the routed polyline. Its crossings are then those of
  // the routed pieces — the very segments place() inserts — by exact orientation signs, kept
  // apart however close (each is a true crossing of what is inserted). Crossings of the unrouted
  // segment instead disagreed with the pieces near a vertex the curve passes at 1e-14: a
  // near-parallel edge through that vertex was "crossed" 3e-9 away and split there, and the
  // piece from the split point ran on the wrong side of the vertex's other edge ("edge ends lie
  // in different faces", found by fuzz_mesh). Arcs keep the unrouted curve and snap crossings
  // to vertices and to each other (their constructions are only known to ~sqrt(ulp)).
  const bool routed = c.is_segment();
  std::vector<int> near_verts;  // end points of the candidate edges, once each
  {
    const int st = ++stamp_;
    for (int e : cand)
      for (int h : {2 * e, 2 * e + 1}) {
        const int v = hes_[h].origin;
        if (vert_stamp_[v] != st) {
          vert_stamp_[v] = st;
          near_verts.push_back(v);
        }
      }
  }
  auto by_u = [](const CurveEvent& a, const CurveEvent& b) { return a.u < b.u || (a.u == b.u && a.rank < b.rank); };
  if (routed) {
    const Box2 rbox = c.bbox().inflated(3 * eps_);
    for (int round = 0; round < 8; ++round) {
      std::sort(ev.begin(), ev.end(), by_u);
      bool added = false;
      for (int v : near_verts) {
        if (!in_box(rbox, verts_[v].p)) continue;
        bool anchor = false;
        for (const CurveEvent& x : ev) anchor = anchor || x.v == v;
        if (anchor) continue;
        for (size_t k = 0; k + 1 < ev.size(); ++k)
          if (Curve::segment(ev[k].p, ev[k + 1].p).distance(verts_[v].p, nullptr) <= eps_) {
            double u;
            c.distance(verts_[v].p, &u);
            ev.push_back({u, v, -1, verts_[v].p, 0});
            added = true;
            break;
          }
      }
      if (!added) break;
    }
  }
  std::sort(ev.begin(), ev.end(), by_u);
  // The pieces whose crossings are sought, with their parameter range on c.
  struct Piece {
    Curve curve;
    double u0, u1;
  };
  std::vector<Piece> pieces;
  if (routed) {
    for (size_t k = 0; k + 1 < ev.size(); ++k)
      if (ev[k].p != ev[k + 1].p) pieces.push_back({Curve::segment(ev[k].p, ev[k + 1].p), ev[k].u, ev[k + 1].u});
  } else {
    pieces.push_back({c, 0.0, 1.0});
  }
  const size_t n_anchors = ev.size();
  std::vector<CurveHit> hits;
  for (const Piece& pc : pieces)
    for (int e : cand) {
      // Collinear within the snap tolerance (both ends of one on the other's line): an overlap,
      // handled by the vertex and T-junction events; a "crossing" found between the two would
      // only be rounding noise of earlier constructions.
      const Curve& ec = edges_[e].curve;
      if (pc.curve.is_segment() && ec.is_segment()) {
        auto line_dist = [](const Curve& l, const Vec2& p) {
          const Vec2 d = l.target() - l.source();
          return std::abs(cross2(d, p - l.source())) / d.norm();
        };
        if ((line_dist(c, ec.source()) <= eps_ && line_dist(c, ec.target()) <= eps_) ||
            (line_dist(ec, c.source()) <= eps_ && line_dist(ec, c.target()) <= eps_))
          continue;
      }
      hits.clear();
      intersect(pc.curve, ec, CurveFrame::of(box_), hits);
      for (const CurveHit& hit : hits) {
        const Vec2 X = hit.p;
        const double u = pc.u0 + hit.ua * (pc.u1 - pc.u0);
        const double r = hit.tangent ? tan_eps_ : eps_;
        int endv = -1;
        for (int h : {2 * e, 2 * e + 1})
          if ((verts_[hes_[h].origin].p - X).norm() <= r) endv = hes_[h].origin;
        for (int h : {2 * e, 2 * e + 1}) {  // a touching stretch running into an end of e
          const Vec2& w = verts_[hes_[h].origin].p;
          if (endv < 0 && hit.tangent && (w - X).norm() <= opt_.join_relative * box_.diagonal() &&
              coincide_towards(ec, pc.curve, X, w, eps_))
            endv = hes_[h].origin;
        }
        if (endv >= 0) {
          bool have = false;
          for (const CurveEvent& x : ev) have = have || x.v == endv;
          if (!have) ev.push_back({u, endv, -1, verts_[endv].p, 0});
          continue;
        }
        bool at_end = false;
        for (int end = 0; end < 2; ++end) {
          const Vec2 P = end ? c.target() : c.source();
          if ((X - P).norm() <= r) {
            at_end = true;
            for (size_t k = 0; k < n_anchors; ++k)  // a free end becomes a T-junction on e, as above
              if (ev[k].v < 0 && ev[k].rank == 2 && ev[k].u == double(end)) {
                ev[k].rank = 1;
                ev[k].e = e;
                ev[k].p = X;
              }
          }
        }
        // A crossing of two segments is exact in sign and merges with nothing; one with an arc
        // keeps its snap radius (near-tangent crossings are only known to ~sqrt(ulp)).
        if (!at_end) ev.push_back({u, -1, e, X, 1, pc.curve.is_segment() && ec.is_segment() ? 0.0 : r});
      }
    }
  std::sort(ev.begin(), ev.end(), by_u);
  // Merge events at the same point; prefer vertex > split > free. Routed: the same vertex, the
  // same coordinates, or within the snap radius of a crossing with an arc. Not routed (an arc):
  // within the snap tolerance.
  std::vector<CurveEvent> m;
  for (const CurveEvent& x : ev) {
    if (!m.empty()) {
      CurveEvent& y = m.back();
      const double radius = routed ? std::max(x.r, y.r) : std::max({eps_, x.r, y.r});
      const bool same = (x.v >= 0 && x.v == y.v) || x.p == y.p ||
                        (radius > 0 && (x.p - y.p).norm() <= radius && !(x.rank == 0 && y.rank == 0));
      if (same) {
        if (x.rank < y.rank) {
          const double u = y.u;
          y = x;
          y.u = std::min(u, x.u);
        }
        continue;
      }
    }
    m.push_back(x);
  }
  // Endpoints stay at u = 0 / 1 positions (a vertex event near an end replaces the end).
  return m;
}

// Stage 2 (clip): which pieces between consecutive events lie in the receiver polygon (a
// non-convex receiver leaves several): midpoint and ends inside or on the outline; the others
// are dropped.
std::vector<char> ReceiverMesh::clip(const Curve& c, const std::vector<CurveEvent>& m) {
  const int n = int(m.size());
  std::vector<char> keep(n - 1, 0);
  for (int i = 0; i + 1 < n; ++i) {
    if (m[i].v >= 0 && m[i].v == m[i + 1].v) continue;
    if ((m[i + 1].p - m[i].p).norm() <= 0) continue;
    const Curve piece = c.sub(m[i].p, m[i + 1].p);
    // Its ends too: a piece shorter than twice the snap distance, running from an outline corner
    // along the outline's extension, has its midpoint on the outline (within the snap distance)
    // and its far end outside (a 1.75e-15 piece above the corner of a 1e-6 x 1e-12 sliver made a
    // vertex outside the receiver, found by fuzz_mesh).
    if (inside_or_on_outline(piece.midpoint()) && inside_or_on_outline(m[i].p) && inside_or_on_outline(m[i + 1].p))
      keep[i] = 1;
    else
      ++stats_.clipped_pieces;
  }
  return keep;
}

// Stage 3 (split): every event bounding a kept piece gets its vertex — crossed and T-junction
// edges are split there (per edge, in order along it), free ends become new vertices.
void ReceiverMesh::split(std::vector<CurveEvent>& m, const std::vector<char>& keep) {
  const int n = int(m.size());
  auto need = [&](int i) { return (i > 0 && keep[i - 1]) || (i + 1 < n && keep[i]); };
  std::vector<int> idx;
  for (int i = 0; i < n; ++i)
    if (need(i) && m[i].rank == 1) idx.push_back(i);
  std::vector<std::pair<double, int>> order;
  for (int i : idx) {
    double ue;
    edges_[m[i].e].curve.distance(m[i].p, &ue);
    order.push_back({ue, i});
  }
  std::sort(order.begin(), order.end(), [&](auto& a, auto& b) {
    return m[a.second].e < m[b.second].e || (m[a.second].e == m[b.second].e && a.first < b.first);
  });
  int cur_orig = -1, cur = -1;
  for (auto& [ue, i] : order) {
    if (m[i].e != cur_orig) {
      cur_orig = m[i].e;
      cur = m[i].e;
    }
    const int w = split_edge(cur, m[i].p);
    m[i].v = w;
    cur = int(edges_.size()) - 1;  // the tail part carries the rest of the original edge
  }
  for (int i = 0; i < n; ++i)
    if (need(i) && m[i].v < 0) m[i].v = new_vertex(m[i].p);
}

// Stage 4 (place): each kept piece either falls on an existing edge between the same two
// vertices on the same support (its generator merges in) or becomes a new edge, which links
// into the rotation at its ends and may close a chain (a face split) or join two CCBs.
void ReceiverMesh::place(const Curve& c, const Generator& g, const std::vector<CurveEvent>& m,
                         const std::vector<char>& keep, const InsertHint& hint, int hint_vertex, InsertResult& res) {
  const int n = int(m.size());
  const GeneratorList gl{g};
  int last = -1;
  for (int i = 0; i + 1 < n; ++i) {
    if (!keep[i]) continue;
    const int u = m[i].v, v = m[i + 1].v;
    if (u == v) continue;
    add_tag(u, g.surface);
    add_tag(v, g.surface);
    Curve piece = c.sub(verts_[u].p, verts_[v].p);
    // A piece of an arc narrower in x than the snap distance is its chord, as a whole arc is in
    // insert() (there its tangent is ill-conditioned: the lower branch's piece from a vertical
    // tangent down to the outline, 2.6e-9 wide and 7e-5 high, left the tangent vertex upwards,
    // along the upper branch: "overlapping edges", found by fuzz_mesh).
    if (piece.is_arc() && std::abs(piece.target().x() - piece.source().x()) <= eps_)
      piece = Curve::segment(piece.source(), piece.target());
    // Overlap: an existing edge u-v on the same support, or (an arc) within the snap distance of
    // it all along: the same edge under snapping. A parabola tangent to an outline edge dipped
    // 1e-14 outside it between two crossings 2e-7 apart, and that sliver of an arc, linked in as
    // an edge of its own, had the receiver on one end and the outside on the other ("edge ends
    // lie in different faces", found by fuzz_mesh).
    int overlap = -1;
    if (verts_[u].out >= 0 && verts_[v].out >= 0) {
      int o = verts_[u].out;
      do {
        if (hes_[o ^ 1].origin == v) {
          const Curve& ec = edges_[o >> 1].curve;
          if ((ec.same_support(piece) &&
               (piece.is_segment() || (ec.midpoint() - piece.midpoint()).norm() <= 1e3 * eps_)) ||
              ((ec.is_arc() || piece.is_arc()) && within_each_other(ec, piece, eps_))) {
            overlap = o;
            break;
          }
        }
        o = hes_[o ^ 1].next;
      } while (o != verts_[u].out);
    }
    if (overlap >= 0) {
      merge_generators(edges_[overlap >> 1].gens, gl);
      touched_edges_.push_back(overlap >> 1);
      ++res.merged;
      ++stats_.merged_pieces;
      last = overlap;
      continue;
    }
    int lonely_face = -1;
    if (verts_[u].out < 0 && verts_[v].out < 0) lonely_face = locate_lonely_face(piece.midpoint(), hint);
    if (i == 0 && hint_vertex >= 0 && hint_vertex == u) ++stats_.hint_vertex_hits;
    const int h = insert_edge(u, v, piece, gl, lonely_face);
    res.pieces.push_back(HalfedgeHandle(h));
    ++res.faces_crossed;
    ++stats_.new_edges;
    last = h;
  }
  if (last >= 0) res.hint.last = HalfedgeHandle(last);
}

VertexHandle ReceiverMesh::find_vertex_with_tags(const std::vector<int>& tags, const Vec2& p, double radius) const {
  std::vector<int> near;
  grid_edges_near(Curve::segment(p, p), radius, near);
  int best = -1;
  double bd = radius;
  for (int e : near)
    for (int h : {2 * e, 2 * e + 1}) {
      const int v = hes_[h].origin;
      const double d = (verts_[v].p - p).norm();
      if (d <= bd && std::includes(verts_[v].tags.begin(), verts_[v].tags.end(), tags.begin(), tags.end())) {
        bd = d;
        best = v;
      }
    }
  return VertexHandle(best);
}

std::vector<FaceHandle> ReceiverMesh::bounded_faces() const {
  std::vector<FaceHandle> r;
  for (int f = 1; f < int(faces_.size()); ++f) r.push_back(FaceHandle(f));
  return r;
}

// ============================================================ face queries
HalfedgeHandle ReceiverMesh::outer_boundary(FaceHandle f) const {
  const int c = faces_[f.i].outer;
  return c >= 0 ? HalfedgeHandle(ccbs_[c].rep) : HalfedgeHandle();
}

std::vector<HalfedgeHandle> ReceiverMesh::holes(FaceHandle f) const {
  std::vector<HalfedgeHandle> r;
  for (int c : faces_[f.i].inner) r.push_back(HalfedgeHandle(ccbs_[c].rep));
  return r;
}

std::vector<HalfedgeHandle> ReceiverMesh::boundary_halfedges(FaceHandle f) const {
  std::vector<HalfedgeHandle> r;
  auto walk = [&](int h0) {
    int h = h0;
    do {
      r.push_back(HalfedgeHandle(h));
      h = hes_[h].next;
    } while (h != h0);
  };
  if (faces_[f.i].outer >= 0) walk(ccbs_[faces_[f.i].outer].rep);
  for (int c : faces_[f.i].inner) walk(ccbs_[c].rep);
  return r;
}

EdgeKind ReceiverMesh::edge_kind(EdgeHandle e) const {
  const int c = hes_[2 * e.i].ccb;
  if (ccbs_[c].face != ccbs_[hes_[2 * e.i + 1].ccb].face) return EdgeKind::Regular;
  if (ccbs_[c].outer) return EdgeKind::Dangly;
  const int h0 = ccbs_[c].rep;
  int h = h0;
  do {
    if (hes_[h ^ 1].ccb != c || ccbs_[hes_[h ^ 1].ccb].face != ccbs_[c].face) return EdgeKind::Dangly;
    h = hes_[h].next;
  } while (h != h0);
  // Every edge of this inner component has both sides in it: a tree touching no boundary.
  // (Its twin being in the same CCB is necessary; a component with a cycle has a CCB elsewhere.)
  return EdgeKind::Lonely;
}

double ReceiverMesh::area(FaceHandle f) const {
  if (f.i == 0) return 0.0;
  // ∮ -(y - y0) dx over every CCB: the same value for any y0 (each CCB is closed), and with y0 a
  // vertex of the face the terms are the face's own size, not its distance from the origin (a
  // 1e-12-high sliver 2e-4 from the origin had faces of area 1e-27 below the rounding of
  // y dx ~ 1e-11 terms: validate() saw negative areas, found by fuzz_mesh).
  const double y0 = verts_[hes_[ccbs_[faces_[f.i].outer].rep].origin].p.y();
  double a = 0;
  for (HalfedgeHandle h : boundary_halfedges(f)) {
    const Curve& c = edges_[h.i >> 1].curve;
    const double dx = c.target().x() - c.source().x();
    const double I = c.is_segment()                      ? 0.5 * ((c.source().y() - y0) + (c.target().y() - y0)) * dx
                     : std::isnan(edges_[h.i >> 1].iydx) ? c.integral_y_dx() - y0 * dx
                                                         : edges_[h.i >> 1].iydx - y0 * dx;
    a -= (h.i & 1) ? -I : I;
  }
  return a;
}

Vec2 ReceiverMesh::interior_point(FaceHandle f) const {
  if (f.i == 0) return box_.lo - Vec2::Constant(0.25 * box_.diagonal() + 1.0);
  const std::vector<HalfedgeHandle> hs = boundary_halfedges(f);
  std::vector<double> ys;
  std::vector<int> es;
  for (HalfedgeHandle h : hs) {
    const int e = h.i >> 1;
    ys.push_back(verts_[hes_[h.i].origin].p.y());
    if (edges_[e].curve.is_arc()) {
      const Box2 b = edges_[e].curve.bbox();
      ys.push_back(b.lo.y());
      ys.push_back(b.hi.y());
    }
    es.push_back(e);
  }
  std::sort(es.begin(), es.end());
  es.erase(std::unique(es.begin(), es.end()), es.end());
  std::sort(ys.begin(), ys.end());
  // Levels closer than the snap tolerance are one level: two vertices of a "horizontal" edge
  // built by different constructions differ in the last bits, and a scanline between them would
  // run along that edge.
  ys.erase(std::unique(ys.begin(), ys.end(), [&](double a, double b) { return b - a <= 4 * eps_; }), ys.end());
  // Each scanline keeps half the gap to its neighbouring levels: the point is scored by its
  // clearance both along the line and across it.
  std::vector<std::pair<double, double>> lines;  // (y, half gap)
  for (size_t i = 0; i + 1 < ys.size(); ++i) lines.push_back({0.5 * (ys[i] + ys[i + 1]), 0.5 * (ys[i + 1] - ys[i])});
  if (lines.size() > 64) {
    std::vector<std::pair<double, double>> pick;
    for (int i = 0; i < 64; ++i) pick.push_back(lines[i * lines.size() / 64]);
    lines.swap(pick);
  }
  double best_w = -1;
  Vec2 best = verts_[hes_[hs[0].i].origin].p;
  std::vector<std::pair<double, int>> xs;
  std::vector<double> tmp;
  std::vector<Vec2> candidates;
  for (const auto& [y, half_gap] : lines) {
    xs.clear();
    for (int e : es) {
      const bool both =
          hes_[2 * e].ccb == hes_[2 * e + 1].ccb || ccbs_[hes_[2 * e].ccb].face == ccbs_[hes_[2 * e + 1].ccb].face;
      tmp.clear();
      edges_[e].curve.xs_at_y(y, tmp);
      for (double x : tmp) xs.push_back({x, both ? 0 : 1});
    }
    std::sort(xs.begin(), xs.end());
    int parity = 0;
    for (size_t i = 0; i + 1 < xs.size(); ++i) {
      parity ^= xs[i].second;
      const double w = std::min(0.5 * (xs[i + 1].first - xs[i].first), half_gap);
      if (!parity) continue;
      candidates.emplace_back(0.5 * (xs[i].first + xs[i + 1].first), y);
      if (w > best_w) {
        best_w = w;
        best = candidates.back();
      }
    }
  }
  // The scanline score measures clearance along and across the line only: in a sliver whose
  // edges are nearly horizontal and converge (aspect 1e-6), the best-scored point can lie within
  // the snap distance of a slanted edge, where locate() answers "on an edge". Only then are the
  // candidates ranked by their true distance to the boundary (the common case is unchanged).
  auto clearance = [&](const Vec2& p) {
    double d = std::numeric_limits<double>::infinity();
    for (int e : es) d = std::min(d, edges_[e].curve.distance(p, nullptr));
    return d;
  };
  if (candidates.size() > 1 && clearance(best) <= 4 * eps_) {
    double best_d = -1;
    for (const Vec2& p : candidates)
      if (const double d = clearance(p); d > best_d) {
        best_d = d;
        best = p;
      }
  }
  return best;
}

std::vector<std::vector<Vec2>> ReceiverMesh::boundary_polylines(FaceHandle f, int n_per_arc) const {
  std::vector<std::vector<Vec2>> out;
  auto walk = [&](int h0) {
    std::vector<Vec2> pl;
    int h = h0;
    do {
      curve(HalfedgeHandle(h)).polyline(pl, n_per_arc, false);
      h = hes_[h].next;
    } while (h != h0);
    out.push_back(pl);
  };
  if (faces_[f.i].outer >= 0) walk(ccbs_[faces_[f.i].outer].rep);
  for (int c : faces_[f.i].inner) walk(ccbs_[c].rep);
  return out;
}

// ============================================================ validation
std::string ReceiverMesh::validate() const { return validate_in(ValidationScope()); }

std::string ReceiverMesh::validate_changes() {
  ValidationScope scope;
  scope.all = false;
  std::vector<char> seen_v(verts_.size()), seen_e(edges_.size()), seen_f(faces_.size());
  auto add = [](std::vector<int>& list, std::vector<char>& seen, int i) {
    if (i >= 0 && i < int(seen.size()) && !seen[i]) {
      seen[i] = 1;
      list.push_back(i);
    }
  };
  auto add_edge = [&](int e) {
    add(scope.edges, seen_e, e);
    for (int h : {2 * e, 2 * e + 1}) {
      add(scope.vertices, seen_v, hes_[h].origin);
      if (hes_[h].ccb >= 0 && hes_[h].ccb < int(ccbs_.size())) add(scope.faces, seen_f, ccbs_[hes_[h].ccb].face);
    }
  };
  for (int e = checked_edges_; e < num_edges(); ++e) add_edge(e);
  for (int e : touched_edges_) add_edge(e);
  for (int v = checked_vertices_; v < num_vertices(); ++v) add(scope.vertices, seen_v, v);
  for (int f = checked_faces_; f < num_faces(); ++f) add(scope.faces, seen_f, f);
  for (EdgeRec& r : edges_)
    if (r.curve.is_arc() && std::isnan(r.iydx)) r.iydx = r.curve.integral_y_dx();
  std::string err = validate_in(scope);
  if (err.empty()) {
    checked_vertices_ = num_vertices();
    checked_edges_ = num_edges();
    checked_faces_ = num_faces();
    touched_edges_.clear();
  }
  return err;
}

std::string ReceiverMesh::validate_in(const ValidationScope& scope) const {
  std::ostringstream err;
  const int H = int(hes_.size()), V = int(verts_.size()), E = int(edges_.size());
  // Half-edge links.
  for (int h = 0; h < H; ++h) {
    const auto& r = hes_[h];
    if (r.next < 0 || r.prev < 0 || r.next >= H || r.prev >= H) {
      err << "half-edge " << h << " unlinked";
      return err.str();
    }
    if (hes_[r.next].prev != h || hes_[r.prev].next != h) {
      err << "next/prev mismatch at half-edge " << h;
      return err.str();
    }
    if (hes_[r.next].origin != hes_[h ^ 1].origin) {
      err << "next of " << h << " does not leave its target";
      return err.str();
    }
    if (r.origin == hes_[h ^ 1].origin) {
      err << "edge " << (h >> 1) << " is a loop";
      return err.str();
    }
    if (r.ccb < 0 || r.ccb >= int(ccbs_.size()) || !ccbs_[r.ccb].alive) {
      err << "half-edge " << h << " in a dead CCB";
      return err.str();
    }
    if (hes_[r.next].ccb != r.ccb) {
      err << "CCB label changes along cycle at " << h;
      return err.str();
    }
  }
  // CCBs and faces.
  long total = 0;
  for (int c = 0; c < int(ccbs_.size()); ++c) {
    const CcbRec& C = ccbs_[c];
    if (!C.alive) continue;
    if (C.rep < 0 || hes_[C.rep].ccb != c) {
      err << "CCB " << c << " representative not in it";
      return err.str();
    }
    int n = 0, h = C.rep;
    do {
      ++n;
      h = hes_[h].next;
    } while (h != C.rep && n <= H);
    if (n != C.size) {
      err << "CCB " << c << " size " << C.size << " but cycle has " << n;
      return err.str();
    }
    total += n;
    const FaceRec& F = faces_[C.face];
    if (C.outer ? F.outer != c : (C.slot < 0 || C.slot >= int(F.inner.size()) || F.inner[C.slot] != c)) {
      err << "CCB " << c << " not listed by its face " << C.face;
      return err.str();
    }
    if (cycle_is_ccw(C.rep) != C.outer) {
      err << "CCB " << c << " of face " << C.face
          << (C.outer ? " is outer but clockwise" : " is a hole but counter-clockwise");
      return err.str();
    }
  }
  if (total != H) {
    err << "CCBs cover " << total << " of " << H << " half-edges";
    return err.str();
  }
  if (faces_[0].outer >= 0) return "unbounded face has an outer boundary";
  auto all_or = [&](const std::vector<int>& listed, int n) {
    std::vector<int> r;
    if (!scope.all) return listed;
    r.resize(n);
    std::iota(r.begin(), r.end(), 0);
    return r;
  };
  for (int f = 1; f < int(faces_.size()); ++f) {  // linear: validate_changes() caches arcs' integrals
    const FaceRec& F = faces_[f];
    if (F.outer < 0 || ccbs_[F.outer].face != f) {
      err << "face " << f << " without outer boundary";
      return err.str();
    }
    if (!(area(FaceHandle(f)) > 0)) {
      err << "face " << f << " has area " << area(FaceHandle(f));
      return err.str();
    }
  }
  std::vector<Box2> hole_box;
  for (int f : all_or(scope.faces, int(faces_.size()))) {
    if (f == 0) continue;
    const FaceRec& F = faces_[f];
    hole_box.assign(F.inner.size(), Box2());
    for (size_t i = 0; i < F.inner.size(); ++i) {
      int h = ccbs_[F.inner[i]].rep;
      do {
        const Box2 b = edges_[h >> 1].curve.bbox();
        hole_box[i].extend(b.lo);
        hole_box[i].extend(b.hi);
        h = hes_[h].next;
      } while (h != ccbs_[F.inner[i]].rep);
    }
    for (size_t i = 0; i < F.inner.size(); ++i) {
      const int c = F.inner[i];
      if (ccbs_[c].face != f) {
        err << "face " << f << " lists foreign hole " << c;
        return err.str();
      }
      const Vec2& p = verts_[hes_[ccbs_[c].rep].origin].p;
      if (winding(ccbs_[F.outer].rep, p) == 0) {
        err << "hole " << c << " of face " << f << " lies outside its outer boundary";
        return err.str();
      }
      // Holes are disjoint components of the boundary, so a vertex of one lies on no other; one
      // inside another hole's cycle belongs to the face that cycle bounds (a hole that a face
      // split failed to move).
      for (size_t j = 0; j < F.inner.size(); ++j)
        if (j != i && hole_box[j].overlaps(Box2{p, p}) && winding(ccbs_[F.inner[j]].rep, p) != 0) {
          err << "hole " << c << " of face " << f << " lies inside its hole " << F.inner[j];
          return err.str();
        }
    }
  }
  // Vertices: outgoing half-edge, rotation order, tags.
  for (int v : all_or(scope.vertices, V)) {
    const int o0 = verts_[v].out;
    if (o0 < 0 || hes_[o0].origin != v) {
      err << "vertex " << v << " has no valid outgoing half-edge";
      return err.str();
    }
    int descents = 0, deg = 0, o = o0;
    do {
      const int ccw = hes_[hes_[o].prev].next == o ? (hes_[o].prev ^ 1) : -1;  // counter-clockwise neighbour
      if (ccw < 0 || hes_[ccw].origin != v) {
        err << "rotation at vertex " << v << " broken";
        return err.str();
      }
      if (compare_dirs(verts_[v].p, dir_key(ccw), dir_key(o), false) < 0) ++descents;
      if (compare_dirs(verts_[v].p, dir_key(ccw), dir_key(o), false) == 0 && ccw != o) {
        err << "overlapping edges at vertex " << v;
        return err.str();
      }
      ++deg;
      o = hes_[o ^ 1].next;
      if (deg > H) {
        err << "rotation at vertex " << v << " does not close";
        return err.str();
      }
    } while (o != o0);
    if (deg >= 2 && descents != 1) {
      err << "edges around vertex " << v << " not in angular order";
      return err.str();
    }
    if (!std::is_sorted(verts_[v].tags.begin(), verts_[v].tags.end())) {
      err << "vertex " << v << " tags unsorted";
      return err.str();
    }
    if (!inside_or_on_outline(verts_[v].p)) {
      err << "vertex " << v << " outside the receiver";
      return err.str();
    }
  }
  // Edges: generators, inside the receiver, no crossings. Each pair of nearby edges once: in a
  // scope, a pair of two listed edges from the lower one.
  std::vector<char> listed(scope.all ? 0 : E);
  for (int e : scope.edges) listed[e] = 1;
  std::vector<CurveHit> hits;
  for (int e : all_or(scope.edges, E)) {
    if (!generators_canonical(edges_[e].gens)) {
      err << "edge " << e << " generator list not canonical";
      return err.str();
    }
    const Curve& c = edges_[e].curve;
    if (c.source() != verts_[hes_[2 * e].origin].p || c.target() != verts_[hes_[2 * e + 1].origin].p) {
      err << "edge " << e << " curve ends differ from its vertices";
      return err.str();
    }
    if (!inside_or_on_outline(c.midpoint())) {
      err << "edge " << e << " outside the receiver";
      return err.str();
    }
    std::vector<int> near;
    grid_edges_near(c, 0.0, near);
    std::sort(near.begin(), near.end());
    near.erase(std::unique(near.begin(), near.end()), near.end());
    for (int e2 : near) {
      if (e2 == e || ((scope.all || listed[e2]) && e2 < e)) continue;
      hits.clear();
      intersect(c, edges_[e2].curve, CurveFrame::of(box_), hits);
      for (const auto& hit : hits) {
        bool at_shared = false;
        const double r = hit.tangent ? tan_eps_ : eps_;
        for (int h : {2 * e, 2 * e + 1})
          if ((verts_[hes_[h].origin].p - hit.p).norm() <= r) at_shared = true;
        for (int h : {2 * e2, 2 * e2 + 1})
          if ((verts_[hes_[h].origin].p - hit.p).norm() <= r) at_shared = true;
        // A touching stretch (see coincide_towards) from the hit to a vertex both edges end at.
        for (int h : {2 * e, 2 * e + 1}) {
          const int v = hes_[h].origin;
          const Vec2& w = verts_[v].p;
          if (!at_shared && hit.tangent && (v == hes_[2 * e2].origin || v == hes_[2 * e2 + 1].origin) &&
              (w - hit.p).norm() <= opt_.join_relative * box_.diagonal() &&
              coincide_towards(c, edges_[e2].curve, hit.p, w, eps_) &&
              coincide_towards(edges_[e2].curve, c, hit.p, w, eps_))
            at_shared = true;
        }
        if (!at_shared) {
          err << "edges " << e << " and " << e2 << " cross at (" << hit.p.transpose() << ")";
          return err.str();
        }
      }
      if (c.is_segment() && edges_[e2].curve.is_segment())
        for (const auto& [a, b] : {std::pair{e, e2}, std::pair{e2, e}}) {  // an end of b inside a
          const Curve& ca = edges_[a].curve;
          for (int h : {2 * b, 2 * b + 1}) {
            const Vec2& w = verts_[hes_[h].origin].p;
            if (w == ca.source() || w == ca.target()) continue;
            if (orient2d(ca.source(), ca.target(), w) == 0 && ca.distance(w, nullptr) == 0) {
              err << "vertex " << hes_[h].origin << " lies inside edge " << a;
              return err.str();
            }
          }
        }
    }
  }
  // Euler: V - E + F = 1 + (connected components), F counting the unbounded face.
  std::vector<int> uf(V);
  std::iota(uf.begin(), uf.end(), 0);
  auto find = [&](int x) {
    while (uf[x] != x) x = uf[x] = uf[uf[x]];
    return x;
  };
  int comps = V;
  for (int e = 0; e < E; ++e) {
    const int a = find(hes_[2 * e].origin), b = find(hes_[2 * e + 1].origin);
    if (a != b) {
      uf[a] = b;
      --comps;
    }
  }
  if (V - E + int(faces_.size()) != 1 + comps) {
    err << "Euler relation fails: V=" << V << " E=" << E << " F=" << faces_.size() << " components=" << comps;
    return err.str();
  }
  return "";
}

}  // namespace penumbra

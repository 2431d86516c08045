// Incremental backprojection (paper §4.1) and the explicit per-face driver.
//
// ---- The update rule: three concurrent lines, one local splice (NOTES §2, checked here) ----
// Seen from P, the visible region V(P) of the emitter is bounded by pieces of lines on the
// emitter plane: emitter edges, and scene edges projected through P. V(P) lies to the LEFT of
// each directed boundary edge (outer loops CCW, holes CW). Each vertex is the crossing of its
// in-line (shared with its predecessor) and out-line (shared with its successor).
// On a discontinuity surface three lines pass through one point; we name them so that
//   L1, L2 meet at the "corner" c12, L3 is the line that sweeps over it:
//     Fig. 7  EV emitter vertex s × scene edge e:  L1 = E(s-1), L2 = E(s), L3 = e'     c12 = V_s
//     Fig. 8  EV emitter edge E × scene vertex v:  L1 = a', L2 = b', L3 = E            c12 = (a|b)
//     Fig. 9a non-emitter EV v × e:                L1 = a', L2 = b', L3 = e'           c12 = (a|b)
//     Fig. 9b E_eEE, E × e1, e2:                   L1 = e1', L2 = e2', L3 = E          c12 = (e1|e2)
//     Fig. 9c EEE e1, e2, e3:                      every choice of L3 is tried
// (a', b' are the silhouette edges at v seen from P). Near the triple point the three lines cut
// six unbounded sectors and one small triangle T; crossing the surface, T shrinks to the point
// and reappears inverted (T'), while every sector keeps its visibility (visibility is locally a
// fixed Boolean formula of the three half-planes: "inside the emitter and not behind a
// blocker"). Only the boundary vertices among c12, c13 = L1×L3, c23 = L2×L3 change. Listing
// the local pictures before/after (c12 present or not, convex or reflex visible corner, L3 on
// the boundary nearby or not) gives exactly these splices, each with its reverse:
//   P1  X→c12→Y, c12 a convex visible corner (L3 cuts the corner off: Fig. 7 "vertex hidden
//       behind an edge"; Fig. 8 a reflex blocker corner leaving the emitter):
//         X→c(in,3)→c(out,3)→Y
//   P1' X→c(Lin,3)→c(3,Lout)→Y, the edge between the two along L3:  X→c12→Y
//   P2  a loop that is exactly the triangle {c12, c13, c23}: removed (the visible corner
//       triangle vanishes).
//   P2' none of c12, c13, c23 present and no boundary piece of L3 around them: a new
//       triangle loop c(Lin,3)→c12→c(Lout,3), oriented CCW at the new point (a corner becoming
//       visible from behind a blocker, Fig. 7).
//   P3  X→α→Y with α = L3×La entered along L3, and Z→β→W with β = L3×Lb left along L3
//       (a blocker corner about to cross L3 into the visible region, Fig. 8 "vertex appears"):
//         X→W and Z→c12→Y — two places spliced: within one loop, the loop splits (the
//       blocker's projection becomes a hole or cuts the region in two); across loops, they merge.
//   P3' Z→c12→Y with c12 a reflex visible corner (a convex blocker corner), and a boundary
//       piece X→W of L3 whose span holds the two new crossings at the new point:
//         X→c(3,out)→Y and Z→c(3,in)→W   (the reverse splice)
//   P4  X'→c(3,a)→c12→Y, L3 arriving along the boundary at La just before the corner (or the
//       mirror image c12→c(a,3) after it): L3 swings across the corner, which is hidden:
//         X'→c(3,b)→Y  (Lb the corner's other line; T lies outside the emitter or blocker)
//   P4' the reverse: c(3,b) entered along L3 and left along Lb:  c(3,a)→c12 (mirror: c12→c(a,3))
//   P5  c(3,in)→c12→c(3,out) consecutive, c12 reflex (a notch of the blocker through L3):
//       the three removed, L3 runs straight on.
//   P5' nothing present but a boundary piece X→W of L3 holding both new crossings:
//         X→c(p,3)→c12→c(q,3)→W, p the crossing nearer X.
// Which splice applies is read from the old lists plus one orientation (convex/reflex at c12 at
// the old face's point) and, for the inserted crossings, their order along L3 at the new
// face's point. P0: where none of the three elements is present and the new triangle is not
// seen, the lists stay (the triple point is hidden or off the emitter). Seen means: at a point of
// the triangle on the emitter (its incentre, near where the lines met: two nearly parallel lines
// make it long and thin), on the visible side of each line where each hides a half-plane of its
// own, and no other polygon on the way; else a shadow ray. Loops the crossing makes from nothing
// (a corner triangle, or a strip between two parallel edges' projections: two E_eEE triple points
// at once, P2' then P1) must be hidden by no other polygon (new_loops_seen). Each result is checked geometrically at
// the new face's point (check()) and by shadow rays (boundary_seen); a failure falls back to the explicit computation.
#include "backprojection/incremental.h"

#include <tbb/blocked_range.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <deque>
#include <limits>
#include <optional>
#include <span>

#include "accel/ray_tracer.h"
#include "backprojection/explicit.h"
#include "backprojection/umbra_certificate.h"
#include "events/contacts.h"
#include "events/voxel_grid.h"
#include "geometry/polygon.h"
#include "geometry/predicates.h"
#include "scene/error.h"

namespace penumbra {

BpMethod parse_bp_method(const std::string& s) {
  if (s == "incremental") return BpMethod::Incremental;
  if (s == "explicit") return BpMethod::Explicit;
  if (s == "none") return BpMethod::None;
  throw InputError("--backprojection: unknown method '" + s + "' (expected incremental, explicit or none)");
}

const char* to_string(BpMethod m) {
  switch (m) {
    case BpMethod::Incremental:
      return "incremental";
    case BpMethod::Explicit:
      return "explicit";
    default:
      return "none";
  }
}

namespace {

// A line on the emitter plane: an emitter edge or a scene line (bp_element.h ids).
struct Line {
  bool emitter = false;
  int id = 0;
  bool operator==(const Line&) const = default;
};

std::array<Line, 2> lines_of(const BpElement& e, const Emitter& m) {
  switch (e.type) {
    case BpElement::Type::EmitterVertex:
      return {Line{true, m.prev(e.a)}, Line{true, e.a}};
    case BpElement::Type::EmitterEdgeSceneEdge:
      return {Line{true, e.a}, Line{false, e.b}};
    default:
      return {Line{false, e.a}, Line{false, e.b}};
  }
}

std::optional<BpElement> element_of(const Line& p, const Line& q, const Emitter& m) {
  if (p == q) return std::nullopt;
  if (p.emitter && q.emitter) {
    if (q.id == m.next(p.id)) return BpElement::emitter_vertex(q.id);
    if (p.id == m.next(q.id)) return BpElement::emitter_vertex(p.id);
    return std::nullopt;
  }
  if (p.emitter) return BpElement::emitter_edge_scene_edge(p.id, q.id);
  if (q.emitter) return BpElement::emitter_edge_scene_edge(q.id, p.id);
  return BpElement::scene_edge_scene_edge(p.id, q.id);
}

// The cyclic lists as a linked structure, so that splices are pointer changes.
struct Work {
  const Emitter* em = nullptr;  // its loops give the emitter edges at each emitter vertex
  std::vector<BpElement> el;
  std::vector<int> nxt, prv;
  std::vector<char> alive;
  int old_count = 0;  // elements [0, old_count) come from the old lists; later ones were added by this crossing

  static Work of(const FaceBackprojection& bp, const Emitter& em) {
    Work w;
    w.em = &em;
    w.old_count = int(bp.elements.size());
    for (int k = 0; k < bp.loops(); ++k) {
      const int b = bp.loop_begin(k), e = bp.loop_end[k];
      for (int i = b; i < e; ++i) {
        w.el.push_back(bp.elements[i]);
        w.nxt.push_back(i + 1 < e ? i + 1 : b);
        w.prv.push_back(i > b ? i - 1 : e - 1);
        w.alive.push_back(1);
      }
    }
    return w;
  }
  int find(const BpElement& e) const {
    for (size_t i = 0; i < el.size(); ++i)
      if (alive[i] && el[i] == e) return int(i);
    return -1;
  }
  int add(const BpElement& e) {
    el.push_back(e);
    nxt.push_back(-1);
    prv.push_back(-1);
    alive.push_back(1);
    return int(el.size()) - 1;
  }
  void link(int a, int b) {
    nxt[a] = b;
    prv[b] = a;
  }
  void kill(int i) { alive[i] = 0; }
  // The one line shared by elements i and j, if exactly one.
  std::optional<Line> shared(int i, int j) const {
    const auto a = lines_of(el[i], *em), b = lines_of(el[j], *em);
    int n = 0;
    Line l;
    for (const Line& x : a)
      for (const Line& y : b)
        if (x == y) l = x, ++n;
    if (n != 1) return std::nullopt;
    return l;
  }
  std::optional<Line> in_line(int i) const { return shared(prv[i], i); }
  std::optional<Line> out_line(int i) const { return shared(i, nxt[i]); }
  // X -> c -> c -> Y at i (a piece shrunk to a point): X -> Y where X and Y share c's line on
  // both sides, else X -> c -> Y. 1: joined, 0: no repeat at i, -1: the loop is too short.
  int join_repeat(int i) {
    const int j = nxt[i];
    if (j == i || !(el[j] == el[i])) return 0;
    const int X = prv[i], Y = nxt[j];
    if (X == j || Y == i) return -1;
    const auto a = shared(X, i), b = shared(j, Y);
    if (a && b && *a == *b) {
      kill(i), kill(j);
      link(X, Y);
    } else {
      kill(j);
      link(i, Y);
    }
    return 1;
  }
  int loop_size(int i) const {
    int n = 1;
    for (int j = nxt[i]; j != i; j = nxt[j]) {
      if (j < 0 || ++n > int(el.size())) return -1;
    }
    return n;
  }

  bool extract(FaceBackprojection& out) const {
    std::vector<char> seen(el.size(), 0);
    std::vector<BpElement> loop;
    for (size_t s = 0; s < el.size(); ++s) {
      if (!alive[s] || seen[s]) continue;
      loop.clear();
      int j = int(s);
      while (!seen[j]) {
        if (!alive[j]) return false;
        seen[j] = 1;
        loop.push_back(el[j]);
        j = nxt[j];
        if (j < 0) return false;
      }
      if (j != int(s)) return false;
      out.add_loop(loop);
    }
    out.canonicalize();
    return true;
  }
};

}  // namespace

IncrementalUpdater::IncrementalUpdater(const Scene& scene, const SceneAdjacency& adj, const RayTracer* tracer)
    : scene_(scene),
      adj_(adj),
      tracer_(tracer),
      eval_(scene),
      tol_(1e-9 * std::max(scene.bounds().extent(), 1e-300)),
      contact_tol_(kContactTolerance * std::max(scene.bounds().extent(), 1e-300)) {
  // Probe points strictly inside each emitter: per triangle, its centroid, and points from each
  // corner a thousandth and half of the way to it.
  probes_.resize(scene.emitters.size());
  for (size_t k = 0; k < scene.emitters.size(); ++k) {
    const Emitter& em = scene.emitters[k];
    for (const auto& t : triangulate_polygon_with_holes(em.vertices, em.hole_begin, em.normal)) {
      const Vec3 c = (em.vertices[t[0]] + em.vertices[t[1]] + em.vertices[t[2]]) / 3.0;
      probes_[k].push_back(c);
      for (int i : t)
        for (double f : {1e-3, 0.5}) probes_[k].push_back(em.vertices[i] + f * (c - em.vertices[i]));
    }
  }
  // The meshing's T-contacts, with its tolerance (events/discontinuity_mesh.cpp).
  resting_ = edges_under_vertices(scene, adj, VoxelGrid(scene), contact_tol_);
  // Collinear chains: at each vertex, two edges of one object leaving it in opposite directions
  // along one line, each between polygons of the same planes, are one line (union-find).
  const int ne = int(scene.edges.size());
  std::vector<int> up(static_cast<size_t>(ne));
  for (int e = 0; e < ne; ++e) up[size_t(e)] = e;
  auto root = [&](int e) {
    while (up[size_t(e)] != e) e = up[size_t(e)] = up[size_t(up[size_t(e)])];
    return e;
  };
  auto same_planes = [&](const Edge& a, const Edge& b) {
    if (a.polygons.size() != b.polygons.size()) return false;
    for (PolygonId p : a.polygons) {
      bool found = false;
      for (PolygonId q : b.polygons) {
        const Polygon &P = scene.polygons[p], &Q = scene.polygons[q];
        found = found || (P.normal.dot(Q.normal) > 1 - 1e-12 && std::abs(P.offset - Q.offset) <= tol_);
      }
      if (!found) return false;
    }
    return true;
  };
  for (size_t v = 0; v < adj.vertex_edges.size(); ++v) {
    const auto& at = adj.vertex_edges[v];
    for (size_t i = 0; i < at.size(); ++i)
      for (size_t j = i + 1; j < at.size(); ++j) {
        const Edge &a = scene.edges[at[i]], &b = scene.edges[at[j]];
        if (a.object != b.object || !same_planes(a, b)) continue;
        const Vec3& x = scene.vertices[v];
        const Vec3 da = scene.vertices[int(a.v0) == int(v) ? a.v1 : a.v0] - x;
        const Vec3 db = scene.vertices[int(b.v0) == int(v) ? b.v1 : b.v0] - x;
        if (!(da.dot(db) < 0) || !(da.cross(db).norm() <= 1e-9 * da.norm() * db.norm())) continue;
        up[size_t(root(at[i]))] = root(at[j]);
      }
  }
  chain_.assign(size_t(ne), -1);
  chain_members_.assign(size_t(ne), {});
  std::vector<int> smallest(size_t(ne), -1);
  for (int e = 0; e < ne; ++e)
    if (smallest[size_t(root(e))] < 0) smallest[size_t(root(e))] = e;
  for (int e = 0; e < ne; ++e) chain_members_[size_t(smallest[size_t(root(e))])].push_back(e);
  for (int e = 0; e < ne; ++e) {
    const int s = smallest[size_t(root(e))];
    if (chain_members_[size_t(s)].size() > 1) chain_[size_t(e)] = s;
  }
}

namespace {

// q lies in polygon p's plane (within tol) and strictly inside it.
bool strictly_in_polygon(const Scene& scene, PolygonId p, const Vec3& q, double tol) {
  const Polygon& poly = scene.polygons[p];
  if (!(std::abs(poly.normal.dot(q) - poly.offset) <= tol)) return false;
  const DropAxisFrame fr(poly.normal);
  std::vector<Vec2> loop;
  for (VertexId v : poly.vertices) loop.push_back(fr.to2(scene.vertices[v]));
  return point_in_polygon(loop, fr.to2(q)) == PolygonSide::Inside;
}

}  // namespace

bool IncrementalUpdater::in_resting_polygon(PolygonId p, const Vec3& q) const {
  return strictly_in_polygon(scene_, p, q, tol_);
}


namespace {

struct Strip {
  Vec3 mid, u;  // a point on its middle, the unit direction along it
  Vec3 across;  // from one of its lines to the other
};

struct Ctx {
  const Scene& scene;
  const SceneAdjacency& adj;
  const BackprojectionEvaluator& eval;
  EmitterId k;
  Vec3 qf, qt;
  const Vec3* receiver_normal;  // the plane of qf and qt (may be null: unknown)
  double tol;                   // 1e-9 of the scene size
  double contact_tol;           // the meshing's contact tolerance (events/contacts.h) of the scene size
  std::string* rule;            // names of the splices applied, for the tests
  const RayTracer* tracer;      // shadow rays deciding whether a new corner triangle is seen (may be null)
  // Faces seen edge-on that the old lists do not show (F0): checked against the result.
  std::vector<PolygonId>* absent_faces;
  // Strips between two lines parallel from the new point that a crossing left as they were
  // ("P0|"): each a point on its middle and the direction along it; checked against the result
  // (parallel_strips_agree).
  std::vector<Strip>* strips;
  const std::vector<std::vector<EdgeId>>* resting;  // per vertex, the edges of other objects it rests on
  const std::vector<int>* chain;                    // per edge, its collinear chain (-1 alone)
  const std::vector<std::vector<int>>* chain_members;
  // The receiver polygon holding qt when it is a face of a closed solid whose plane cuts the
  // emitter (-1 otherwise): then the crossing of two lines parallel on the emitter plane is the
  // pair of their crossings with the horizon (expand_horizon_strips).
  PolygonId closed_receiver = -1;
};

// The edges of other objects whose interior holds scene vertex v (a T-contact: a chair leg's end
// on its hub's side, a book's corner on its taller neighbour's edge).
std::span<const EdgeId> resting_on(const Ctx& c, int v) {
  if (v < 0 || v >= int(c.resting->size())) return {};
  return (*c.resting)[size_t(v)];
}

// Scene lines a and b are two edges of one collinear chain: one line on the emitter plane.
bool same_chain(const Ctx& c, const Line& a, const Line& b) {
  if (a.emitter || b.emitter || a.id < 0 || b.id < 0 || a.id == b.id) return false;
  const int ca = (*c.chain)[size_t(a.id)];
  return ca >= 0 && ca == (*c.chain)[size_t(b.id)];
}

bool one_line(const Ctx& c, const Line& a, const Line& b) { return a == b || same_chain(c, a, b); }

// Which of element i's two lines (0, 1) it shares with element j, counting the edges of a
// collinear chain as one line; -1 unless exactly one.
int piece_component(const Ctx& c, const Work& w, int i, int j) {
  const auto li = lines_of(w.el[size_t(i)], *w.em), lj = lines_of(w.el[size_t(j)], *w.em);
  int k = -1, n = 0;
  for (int a = 0; a < 2; ++a)
    for (int b = 0; b < 2; ++b)
      if (one_line(c, li[size_t(a)], lj[size_t(b)])) k = a, ++n;
  return n == 1 ? k : -1;
}

// Element `el` with its line k replaced by L.
std::optional<BpElement> with_line(const BpElement& el, int k, const Line& L, const Emitter& m) {
  auto ls = lines_of(el, m);
  ls[size_t(k)] = L;
  return element_of(ls[0], ls[1], m);
}

// Direction of line L on the emitter plane seen from q (for ordering points along it).
Vec3 line_direction(const Ctx& c, const Line& L, const Vec3& q) {
  const Emitter& em = c.scene.emitters[c.k];
  if (L.emitter) return em.vertices[size_t(em.next(L.id))] - em.vertices[L.id];
  Vec3 n;
  if (L.id >= 0) {
    const Edge& e = c.scene.edges[L.id];
    n = (c.scene.vertices[e.v0] - q).cross(c.scene.vertices[e.v1] - q);
  } else if (is_plane_trace(L.id)) {
    n = c.scene.polygons[plane_trace_polygon(L.id)].normal;
  } else {
    n = Vec3::Zero();
  }
  return n.cross(em.normal);
}

// Silhouette edges at scene vertex v seen from q: boundary edges of open surfaces, and edges
// whose two polygons face q on opposite sides.
std::vector<int> silhouette_at(const Ctx& c, int v, const Vec3& q) {
  std::vector<int> out;
  if (v < 0 || v >= int(c.adj.vertex_edges.size())) return out;
  for (EdgeId e : c.adj.vertex_edges[v]) {
    const auto& ps = c.scene.edges[e].polygons;
    if (ps.size() == 1)
      out.push_back(e);
    else if (ps.size() == 2) {
      const Polygon& a = c.scene.polygons[ps[0]];
      const Polygon& b = c.scene.polygons[ps[1]];
      if ((a.normal.dot(q) - a.offset > 0) != (b.normal.dot(q) - b.offset > 0)) out.push_back(e);
    }
  }
  return out;
}

// One triple point (see the top of the file): the three lines, their crossings and which of them
// the old lists hold. The splices are grouped by what is present: the corner c12 (P1, P2, P3',
// P4, P5), both crossings with L3 (P1', P3), one of them (P4'), or none (P2', P5').
struct Triple {
  Line L1, L2, L3;
  BpElement e12, e13, e23;
  int i12 = -1, i13 = -1, i23 = -1;  // indices in the work lists, -1 when absent
  Vec3 d3;                           // direction of L3 at the new point (orders points along it)
};

Vec3 pos_new(const Ctx& c, const BpElement& e) { return c.eval.position(c.k, e, c.qt); }

// The one boundary piece X -> W along L3 whose span (at the new point) holds both a and b.
bool find_piece(const Ctx& c, const Work& w, const Triple& t, const Vec3& a, const Vec3& b, int* out_x) {
  int found = 0;
  const double ta = t.d3.dot(a), tb = t.d3.dot(b);
  for (size_t x = 0; x < w.el.size(); ++x) {
    if (!w.alive[x]) continue;
    const auto ol = w.out_line(int(x));
    if (!ol || !(*ol == t.L3)) continue;
    const double tx = t.d3.dot(pos_new(c, w.el[x])), tw = t.d3.dot(pos_new(c, w.el[w.nxt[x]]));
    const double lo = std::min(tx, tw), hi = std::max(tx, tw);
    if (ta > lo && ta < hi && tb > lo && tb < hi) *out_x = int(x), ++found;
  }
  return found == 1;
}

// The corner c12 is on the boundary.
bool flip_at_corner(const Ctx& c, Work& w, const Triple& t) {
  const Emitter& m = *w.em;
  const Vec3& en = c.scene.emitters[c.k].normal;
  const int i12 = t.i12;
  const auto in = w.in_line(i12), out = w.out_line(i12);
  if (!in || !out || *in == *out) return false;
  const int X = w.prv[i12], Y = w.nxt[i12];
  const BpElement cin = *element_of(*in, t.L3, m), cout = *element_of(*out, t.L3, m);
  // P2: the corner triangle vanishes.
  if (w.loop_size(i12) == 3 && w.el[X] == cin && w.el[Y] == cout) {
    w.kill(X), w.kill(i12), w.kill(Y);
    *c.rule += "P2 ";
    return true;
  }
  // P4: L3 arrives along the boundary at c(3,in) just before the corner (or leaves at c(out,3)
  // just after it) and swings across the corner: the pair becomes the one crossing of L3 with
  // the corner's other line.
  {
    const auto ix = w.in_line(X), oy = w.out_line(Y);
    const bool before = w.el[X] == cin && ix && *ix == t.L3, after = w.el[Y] == cout && oy && *oy == t.L3;
    if (before != after) {
      if (before) {
        if (w.find(cout) >= 0) return false;
        const int XX = w.prv[X], a = w.add(cout);
        w.kill(X), w.kill(i12);
        w.link(XX, a), w.link(a, Y);
      } else {
        if (w.find(cin) >= 0) return false;
        const int YY = w.nxt[Y], a = w.add(cin);
        w.kill(i12), w.kill(Y);
        w.link(X, a), w.link(a, YY);
      }
      *c.rule += "P4 ";
      return true;
    }
  }
  // The corner's convexity before the event: at the old point, or, for a corner that an earlier
  // triple point of this crossing made (a new corner triangle about to be cut by the next
  // line: two parallel scene edges' strip opening across two emitter edges), between the two
  // events, where it has the shape it has at the new point.
  const Vec3& qc = std::max({X, i12, Y}) >= w.old_count ? c.qt : c.qf;
  const Vec3 px = c.eval.position(c.k, w.el[X], qc), pc = c.eval.position(c.k, w.el[i12], qc),
             py = c.eval.position(c.k, w.el[Y], qc);
  const double turn = (pc - px).cross(py - pc).dot(en);
  if (turn > 0) {
    // P1: L3 cuts the convex visible corner off.
    if (w.find(cin) >= 0 || w.find(cout) >= 0) return false;
    const int a = w.add(cin), b = w.add(cout);
    w.kill(i12);
    w.link(X, a), w.link(a, b), w.link(b, Y);
    *c.rule += "P1 ";
    return true;
  }
  if (!(turn < 0)) return false;
  // P5: the blocker's notch through L3 withdraws.
  if (w.el[X] == cin && w.el[Y] == cout) {
    const int XX = w.prv[X], YY = w.nxt[Y];
    if (XX == Y) return false;
    w.kill(X), w.kill(i12), w.kill(Y);
    w.link(XX, YY);
    *c.rule += "P5 ";
    return true;
  }
  // P3': the convex blocker corner c12 leaves across a boundary piece of L3.
  if (w.find(cin) >= 0 || w.find(cout) >= 0) return false;
  int px3 = -1;
  if (!find_piece(c, w, t, pos_new(c, cin), pos_new(c, cout), &px3)) return false;
  const int W = w.nxt[px3];
  const double tx = t.d3.dot(pos_new(c, w.el[px3])), tw = t.d3.dot(pos_new(c, w.el[W]));
  const double to = t.d3.dot(pos_new(c, cout)), ti = t.d3.dot(pos_new(c, cin));
  if (!((to - tx) * (tw - tx) > 0 && std::abs(to - tx) < std::abs(ti - tx))) return false;  // X, c(3,out), c(3,in), W
  const int a = w.add(cout), b = w.add(cin);
  w.kill(i12);
  w.link(px3, a), w.link(a, Y), w.link(X, b), w.link(b, W);
  *c.rule += "P3' ";
  return true;
}

// Both crossings c13, c23 are on the boundary (the corner is not).
bool flip_two_crossings(const Ctx& c, Work& w, const Triple& t) {
  // P1' (the two consecutive, joined along L3): the corner appears.
  for (auto [f, s] : {std::pair{t.i13, t.i23}, std::pair{t.i23, t.i13}}) {
    if (w.nxt[f] != s) continue;
    const auto ol = w.out_line(f);
    if (!ol || !(*ol == t.L3)) continue;
    const int X = w.prv[f], Y = w.nxt[s];
    if (X == s) return false;
    const int a = w.add(t.e12);
    w.kill(f), w.kill(s);
    w.link(X, a), w.link(a, Y);
    *c.rule += "P1' ";
    return true;
  }
  // P3: alpha entered along L3, beta left along L3: splice.
  for (auto [alpha, beta] : {std::pair{t.i13, t.i23}, std::pair{t.i23, t.i13}}) {
    const auto ia = w.in_line(alpha), ob = w.out_line(beta);
    if (!ia || !ob || !(*ia == t.L3) || !(*ob == t.L3)) continue;
    const int X = w.prv[alpha], Y = w.nxt[alpha], Z = w.prv[beta], W = w.nxt[beta];
    if (X == beta || W == alpha) return false;
    const int a = w.add(t.e12);
    w.kill(alpha), w.kill(beta);
    w.link(X, W), w.link(Z, a), w.link(a, Y);
    *c.rule += "P3 ";
    return true;
  }
  return false;
}

// P4': the one crossing of L3 with a corner line present, L3 swinging back across the corner:
// c(3,b) entered along L3 becomes c(3,a) -> c12; c(b,3) left along L3 becomes c12 -> c(a,3).
bool flip_one_crossing(const Ctx& c, Work& w, const Triple& t) {
  const int i = t.i13 >= 0 ? t.i13 : t.i23;
  const Line Lb = t.i13 >= 0 ? t.L1 : t.L2, La = t.i13 >= 0 ? t.L2 : t.L1;
  const auto in = w.in_line(i), out = w.out_line(i);
  if (!in || !out) return false;
  const int X = w.prv[i], Y = w.nxt[i];
  const BpElement ca = *element_of(La, t.L3, *w.em);
  if (*in == t.L3 && *out == Lb) {
    const int a = w.add(ca), b = w.add(t.e12);
    w.kill(i);
    w.link(X, a), w.link(a, b), w.link(b, Y);
  } else if (*in == Lb && *out == t.L3) {
    const int a = w.add(t.e12), b = w.add(ca);
    w.kill(i);
    w.link(X, a), w.link(a, b), w.link(b, Y);
  } else {
    return false;
  }
  *c.rule += "P4' ";
  return true;
}

// Which side of line L is visible at X (a point of the emitter plane), seen from q: +1 the side
// nothing on L hides (inside the emitter for an emitter edge; away from the edge's blocker
// for a scene edge, whose polygons' projections all lie on one side of e' near it), -1 the other,
// 0 unknown (a plane trace, an edge whose polygons project to both sides or are seen edge-on).
int visible_side(const Ctx& c, const Line& L, const Vec3& q, const Vec3& X) {
  const Emitter& em = c.scene.emitters[c.k];
  if (L.emitter) {
    const Vec3& a = em.vertices[L.id];
    const Vec3 d = em.vertices[size_t(em.next(L.id))] - a;
    const double s = em.normal.dot(d.cross(X - a));
    return s > 0 ? 1 : s < 0 ? -1 : 0;
  }
  if (L.id < 0) return 0;
  const Edge& e = c.scene.edges[L.id];
  const Vec3 &v0 = c.scene.vertices[e.v0], &v1 = c.scene.vertices[e.v1];
  const Vec3 n = (v0 - q).cross(v1 - q);  // the plane of q and e: its trace on the emitter plane is e'
  int blocker = 0;
  for (PolygonId pid : e.polygons) {
    const Polygon& p = c.scene.polygons[pid];
    // Into the polygon, perpendicular to e in its plane (the polygon is CCW about its normal, so
    // its inside lies to the left of each of its edges in vertex order).
    const size_t nv = p.vertices.size();
    Vec3 dir = Vec3::Zero();
    for (size_t i = 0; i < nv; ++i)
      if (p.edges[i] == L.id) dir = c.scene.vertices[p.vertices[(i + 1) % nv]] - c.scene.vertices[p.vertices[i]];
    const double s = n.dot(p.normal.cross(dir));
    // A polygon seen edge-on (the receiver's own, where q lies in its plane) hides no half-plane.
    if (!(std::abs(s) > 1e-12 * n.norm() * dir.squaredNorm())) continue;
    const int side = s > 0 ? 1 : -1;
    if (blocker != 0 && side != blocker) return 0;  // not a silhouette edge from q
    blocker = side;
  }
  if (blocker == 0) return 0;
  const double x = n.dot(X - q);
  return x == 0 ? 0 : (x > 0) == (blocker > 0) ? -1 : 1;
}

// Whether lines a and b each hide a half-plane of their own near their crossing: not two scene
// edges with a common vertex (the blocker there is a wedge, convex or reflex), nor two emitter
// edges at a reflex emitter vertex.
bool lines_independent(const Ctx& c, const Line& a, const Line& b) {
  const Emitter& em = c.scene.emitters[c.k];
  if (a.emitter && b.emitter) {
    const int s = em.next(a.id) == b.id ? b.id : em.next(b.id) == a.id ? a.id : -1;
    if (s < 0) return true;
    const Vec3 &p = em.vertices[size_t(em.prev(s))], &v = em.vertices[s], &n = em.vertices[size_t(em.next(s))];
    return em.normal.dot((v - p).cross(n - v)) > 0;  // convex: inside = both half-planes
  }
  if (a.emitter || b.emitter) return true;
  if (a.id < 0 || b.id < 0) return false;
  const Edge &x = c.scene.edges[a.id], &y = c.scene.edges[b.id];
  return x.v0 != y.v0 && x.v0 != y.v1 && x.v1 != y.v0 && x.v1 != y.v1;
}

// The lines of the outline's corner at v' seen from q: v's silhouette edges, except where v rests
// on an edge f of another object (a T-contact) with f a silhouette from q: then v' lies on f', the
// two objects' outline has its corner between f' and the silhouette edge of v's object that
// leaves f' on the side f's blocker does not hide, and the other silhouette edge runs behind that
// blocker. (Points near v on an edge (v, w) project on w's side of the plane of q and f, so the
// side of w decides.) A silhouette edge whose other end w also lies on f runs along f' (a chair
// leg's end edge on its hub's edge): its side is 0 in exact arithmetic and rounding alone would
// pick it, so it is never taken; the corner is the other edge's with f when that one leaves f' on
// the open side, else there is none to name (empty: the caller falls back).
std::vector<int> corner_silhouette(const Ctx& c, int v, const Vec3& q) {
  std::vector<int> sil = silhouette_at(c, v, q);
  if (sil.size() != 2) return sil;
  auto other_end = [&](int e) {
    const Edge& ed = c.scene.edges[e];
    return int(int(ed.v0) == v ? ed.v1 : ed.v0);
  };
  const double contact_tol = c.contact_tol;
  auto on_f = [&](int w, EdgeId f) {
    const auto under = resting_on(c, w);
    if (std::find(under.begin(), under.end(), f) != under.end()) return true;
    const Edge& fe = c.scene.edges[f];
    const Vec3 &f0 = c.scene.vertices[fe.v0], &f1 = c.scene.vertices[fe.v1], &x = c.scene.vertices[w];
    const Vec3 d = f1 - f0;
    return (x - f0).cross(d).norm() <= contact_tol * d.norm();
  };
  for (EdgeId f : resting_on(c, v)) {
    const int wa = other_end(sil[0]), wb = other_end(sil[1]);
    const bool along_a = on_f(wa, f), along_b = on_f(wb, f);
    if (along_a || along_b) {
      if (along_a && along_b) return {};
      const int g = along_a ? sil[1] : sil[0];
      if (visible_side(c, Line{false, f}, q, c.scene.vertices[along_a ? wb : wa]) > 0) return {g, f};
      return {};
    }
    const int sa = visible_side(c, Line{false, f}, q, c.scene.vertices[wa]);
    const int sb = visible_side(c, Line{false, f}, q, c.scene.vertices[wb]);
    if (sa > 0 && sb < 0) return {sil[0], f};
    if (sb > 0 && sa < 0) return {sil[1], f};
  }
  return sil;
}

// The explicit lists at a T-contact vertex v resting on f: the corner a|b of v's object and the
// crossing b|f, both at v' (b' and f' pass through v'), joined by a piece of b' that the
// rounding of the contact leaves a few ulps long. They are the one corner a|f of the outline
// (corner_silhouette); X -> a|b -> b|f -> Y becomes X -> a|f -> Y (and the mirror image), so
// the update rules find the corner they look for. Positions move by that rounding only.
bool normalize_resting(const Ctx& c, Work& w) {
  const Emitter& m = *w.em;
  auto common_vertex = [&](int a, int b) {
    if (a < 0 || b < 0) return -1;
    const Edge &x = c.scene.edges[a], &y = c.scene.edges[b];
    if (x.v0 == y.v0 || x.v0 == y.v1) return int(x.v0);
    if (x.v1 == y.v0 || x.v1 == y.v1) return int(x.v1);
    return -1;
  };
  bool changed = false;
  for (size_t i = 0; i < w.el.size(); ++i) {
    if (!w.alive[i] || w.el[i].type != BpElement::Type::SceneEdgeSceneEdge) continue;
    for (const int j : {w.nxt[i], w.prv[i]}) {
      if (j == int(i) || w.el[j].type != BpElement::Type::SceneEdgeSceneEdge) continue;
      const auto b = w.shared(int(i), j);
      if (!b || b->id < 0) continue;
      const auto li = lines_of(w.el[i], m), lj = lines_of(w.el[j], m);
      const Line a = li[0] == *b ? li[1] : li[0], f = lj[0] == *b ? lj[1] : lj[0];
      const int v = common_vertex(a.id, b->id);
      const auto under = resting_on(c, v);
      if (v < 0 || f.id < 0 || std::find(under.begin(), under.end(), f.id) == under.end()) continue;
      const BpElement af = *element_of(a, f, m);
      if (w.find(af) >= 0) continue;
      // The piece is the contact's rounding only: v lies within the contact tolerance of f, so
      // seen from q its projection v' lies within that tolerance, magnified by the projection
      // (|v' - q| / |v - q|), of f', and along b' within that over the sine of the angle
      // between b' and f'. A longer piece is a boundary of its own.
      {
        const Vec3 pv = c.eval.position(c.k, w.el[i], c.qf), pf = c.eval.position(c.k, w.el[j], c.qf);
        const Vec3 db = line_direction(c, *b, c.qf), df = line_direction(c, f, c.qf);
        const double nb = db.norm(), nf = df.norm(), dv = (c.scene.vertices[size_t(v)] - c.qf).norm();
        if (!(nb > 0 && nf > 0 && dv > 0)) continue;
        const double sine = db.cross(df).norm() / (nb * nf), mag = (pv - c.qf).norm() / dv;
        if (!((pv - pf).norm() * sine <= 2 * c.contact_tol * mag)) continue;
      }
      const int X = j == w.nxt[i] ? w.prv[i] : w.prv[j], Y = j == w.nxt[i] ? w.nxt[j] : w.nxt[i];
      if (X == j || Y == int(i) || X == Y) continue;
      const int n = w.add(af);
      if (!w.shared(X, n) || !w.shared(n, Y)) {
        w.kill(n);
        continue;
      }
      w.kill(int(i)), w.kill(j);
      w.link(X, n), w.link(n, Y);
      changed = true;
      break;
    }
  }
  return changed;
}

// The segment from `from` to `target` meets no polygon (but those `ignore` names) at a point
// strictly inside it, decided in double precision for every polygon that may meet it (the
// tracer's BVH over a thin pyramid from `from` around `target`: conservative): near a receiver
// or between two edges a few ulps apart, single-precision traversal reports faces the segment
// passes by, and walking on past a hit it rejects (from its t, or past the stretch where a
// grazing segment stays within its error of the receiver) skipped every other polygon there too
// (a face right behind a neighbour's edge). A polygon whose plane holds `from` (the receiver, or
// one coplanar with it) or `target` is not crossed strictly.
template <class Ignore>
bool segment_clear(const Scene& scene, const RayTracer& tracer, const Vec3& from, const Vec3& target, double tol,
                   Ignore&& ignore) {
  const Vec3 d = target - from;
  if (!(d.norm() > 0)) return true;
  const Vec3 u = d.unitOrthogonal(), v = d.normalized().cross(u);
  const std::vector<Vec3> base = {target + tol * u, target + tol * (-0.5 * u + 0.8660254037844386 * v),
                                  target + tol * (-0.5 * u - 0.8660254037844386 * v)};
  std::vector<PolygonId> near;
  tracer.polygons_in_pyramid(from, base, near);
  std::vector<Vec2> loop;
  for (PolygonId p : near) {
    const Polygon& hp = scene.polygons[p];
    const double s0 = hp.normal.dot(from) - hp.offset, s1 = hp.normal.dot(target) - hp.offset;
    if (!((s0 > tol && s1 < -tol) || (s0 < -tol && s1 > tol))) continue;
    if (ignore(p)) continue;
    const Vec3 x = from + (s0 / (s0 - s1)) * d;
    const DropAxisFrame fr(hp.normal);
    loop.clear();
    for (VertexId w : hp.vertices) loop.push_back(fr.to2(scene.vertices[w]));
    if (point_in_polygon(loop, fr.to2(x)) == PolygonSide::Inside) return false;
  }
  return true;
}

// A segment from q to target meets no polygon other than those of the lines' scene edges (the
// ray to a new corner triangle passes between those edges, too close for single-precision
// tracing to tell which side).
bool seen_past_lines(const Ctx& c, const Vec3& target, const std::vector<Line>& lines) {
  return segment_clear(c.scene, *c.tracer, c.qt, target, c.tol, [&](PolygonId hit) {
    for (const Line& L : lines)
      if (!L.emitter && L.id >= 0)
        for (PolygonId p : c.scene.edges[L.id].polygons)
          if (p == hit) return true;
    return false;
  });
}

}  // namespace

bool segment_clear(const Scene& scene, const RayTracer& tracer, const Vec3& from, const Vec3& target, double tol) {
  return segment_clear(scene, tracer, from, target, tol, [](PolygonId) { return false; });
}

namespace {

// `poly` clipped to the half-space m · (x − o) ≥ 0.
void clip_to_halfspace(std::vector<Vec3>& poly, const Vec3& m, const Vec3& o) {
  auto side = [&](const Vec3& x) { return m.dot(x - o); };
  std::vector<Vec3> out;
  for (size_t j = 0; j < poly.size(); ++j) {
    const Vec3 &x = poly[j], &y = poly[(j + 1) % poly.size()];
    const double sx = side(x), sy = side(y);
    if (sx >= 0) out.push_back(x);
    if ((sx >= 0) != (sy >= 0)) out.push_back(x + (sx / (sx - sy)) * (y - x));
  }
  poly = std::move(out);
}

// `poly` clipped to the side of the line o + s d (in the plane of normal `nrm`) where
// nrm · (d × (x − o)) ≥ 0: the inner side of an edge of a loop that is CCW about nrm.
void clip_to_inner_side(std::vector<Vec3>& poly, const Vec3& nrm, const Vec3& o, const Vec3& d) {
  clip_to_halfspace(poly, nrm.cross(d), o);
}

// A point of the new corner triangle a, b, c (on the emitter plane) to decide whether it is seen:
// its incentre (near its shortest side, which is where the three lines met: when two of them
// are nearly parallel the triangle is long and thin, and the strip between them is seen from
// there on even where a blocker hides its far part), else, when that lies off the emitter, the
// centroid of the triangle clipped to a convex emitter without holes, else the centroid.
Vec3 triangle_witness(const Emitter& em, const Vec3& a, const Vec3& b, const Vec3& c, bool ccw) {
  const double la = (b - c).norm(), lb = (c - a).norm(), lc = (a - b).norm();
  const Vec3 centroid = (a + b + c) / 3.0;
  const Vec3 incentre = la + lb + lc > 0 ? Vec3((la * a + lb * b + lc * c) / (la + lb + lc)) : centroid;
  const DropAxisFrame fr(em.normal);
  std::vector<std::vector<Vec2>> loops(size_t(em.loops()));
  for (size_t k = 0; k < em.vertices.size(); ++k) loops[size_t(em.loop_of(int(k)))].push_back(fr.to2(em.vertices[k]));
  if (point_in_loops(loops, fr.to2(incentre)) == PolygonSide::Inside) return incentre;
  const int n = int(em.vertices.size());
  if (em.loops() != 1) return centroid;
  for (int i = 0; i < n; ++i) {
    const Vec3 &p = em.vertices[size_t(em.prev(i))], &v = em.vertices[i], &q = em.vertices[size_t(em.next(i))];
    if (!(em.normal.dot((v - p).cross(q - v)) > 0)) return centroid;
  }
  std::vector<Vec3> poly = ccw ? std::vector<Vec3>{a, b, c} : std::vector<Vec3>{a, c, b};
  for (int i = 0; i < n && !poly.empty(); ++i) {
    const Vec3& o = em.vertices[i];
    clip_to_inner_side(poly, em.normal, o, em.vertices[size_t(em.next(i))] - o);
  }
  if (poly.size() < 3) return centroid;
  // Area centroid of the clipped polygon (a fan from its first vertex).
  Vec3 sum = Vec3::Zero();
  double total = 0;
  for (size_t j = 1; j + 1 < poly.size(); ++j) {
    const double w = std::abs(em.normal.dot((poly[j] - poly[0]).cross(poly[j + 1] - poly[0])));
    sum += w * (poly[0] + poly[j] + poly[j + 1]) / 3.0;
    total += w;
  }
  return total > 0 ? Vec3(sum / total) : centroid;
}

// The part of polygon `pid` inside the cone from the new point over the convex loop `pts` (on
// the emitter plane, CCW about its normal: the planes through q and each loop edge, the loop
// inside) and in front of the emitter's plane, projected through q onto it: the part of the loop
// it hides. (Clipped in space, a polygon reaching behind q or beyond the emitter keeps only what
// it hides.)
std::vector<Vec3> hidden_part(const Ctx& c, PolygonId pid, const std::vector<Vec3>& pts) {
  const Emitter& em = c.scene.emitters[c.k];
  const double e_off = em.normal.dot(em.vertices[0]);
  const double q_side = em.normal.dot(c.qt) - e_off;  // q lies on the emitter's front (> 0)
  const size_t n = pts.size();
  std::vector<Vec3> part;
  for (VertexId v : c.scene.polygons[pid].vertices) part.push_back(c.scene.vertices[v]);
  for (size_t i = 0; i < n && !part.empty(); ++i)
    clip_to_halfspace(part, (pts[(i + 1) % n] - c.qt).cross(pts[i] - c.qt) * (q_side > 0 ? 1.0 : -1.0), c.qt);
  if (!part.empty()) clip_to_halfspace(part, em.normal * (q_side > 0 ? 1.0 : -1.0), em.vertices[0]);
  std::vector<Vec3> proj;
  for (const Vec3& x : part) {
    const Vec3 d = x - c.qt;
    const double dn = em.normal.dot(d);
    if (std::abs(dn) > 0) proj.push_back(c.qt + ((e_off - em.normal.dot(c.qt)) / dn) * d);  // the apex q adds nothing
  }
  return proj;
}

// Area of a polygon on the emitter plane about its normal n (a fan from its first vertex).
double signed_area(const std::vector<Vec3>& p, const Vec3& n) {
  double a = 0;
  for (size_t j = 1; j + 1 < p.size(); ++j) a += n.dot((p[j] - p[0]).cross(p[j + 1] - p[0]));
  return 0.5 * a;
}

// The emitter is one convex loop.
bool convex_emitter(const Emitter& em) {
  if (em.loops() != 1) return false;
  const int ne = int(em.vertices.size());
  for (int i = 0; i < ne; ++i) {
    const Vec3 &p = em.vertices[size_t(em.prev(i))], &v = em.vertices[size_t(i)], &q = em.vertices[size_t(em.next(i))];
    if (!(em.normal.dot((v - p).cross(q - v)) > 0)) return false;
  }
  return true;
}

// `poly` (on the emitter plane) clipped to a convex emitter.
void clip_to_emitter(std::vector<Vec3>& poly, const Emitter& em) {
  const int ne = int(em.vertices.size());
  for (int i = 0; i < ne && !poly.empty(); ++i)
    clip_to_inner_side(poly, em.normal, em.vertices[size_t(i)],
                       em.vertices[size_t(em.next(i))] - em.vertices[size_t(i)]);
}

// The convex polygon `t` (on the emitter plane, CCW about its normal, inside the emitter) is
// hidden from the new point: the projections of the scene's convex polygons (those in the cone
// over it, but the receiver's plane) cover it, up to 1e-9 of its area. Decided by subtracting
// each projection from it (convex pieces, each cut along the projection's edges); false where a
// polygon there is not convex.
bool region_covered(const Ctx& c, const std::vector<Vec3>& t) {
  if (!c.tracer) return false;
  const Vec3& en = c.scene.emitters[c.k].normal;
  const double total = signed_area(t, en);
  if (t.size() < 3 || total == 0) return true;  // nothing of it on the emitter
  if (!(total > 0)) return false;
  std::vector<PolygonId> cand;
  c.tracer->polygons_in_pyramid(c.qt, t, cand);
  const std::vector<Vec3>& tri = t;
  std::vector<std::vector<Vec3>> pieces = {t}, next;
  for (PolygonId pid : cand) {
    const Polygon& p = c.scene.polygons[pid];
    if (std::abs(p.normal.dot(c.qt) - p.offset) <= c.tol) continue;  // the receiver's plane
    const size_t nv = p.vertices.size();
    for (size_t i = 0; i < nv; ++i) {
      const Vec3 &x = c.scene.vertices[p.vertices[(i + nv - 1) % nv]], &y = c.scene.vertices[p.vertices[i]],
                 &z = c.scene.vertices[p.vertices[(i + 1) % nv]];
      if (p.normal.dot((y - x).cross(z - y)) < 0) return false;
    }
    std::vector<Vec3> h = hidden_part(c, pid, tri);
    const double ha = signed_area(h, en);
    if (!(std::abs(ha) > 1e-12 * total)) continue;
    if (ha < 0) std::reverse(h.begin(), h.end());
    next.clear();
    for (std::vector<Vec3> r : pieces) {
      for (size_t k = 0; k < h.size() && !r.empty(); ++k) {
        const Vec3 &o = h[k], d = h[(k + 1) % h.size()] - o;
        if (!(d.norm() > 0)) continue;
        std::vector<Vec3> out = r;
        clip_to_inner_side(out, en, o, -d);  // right of the edge: outside the projection
        if (signed_area(out, en) > 1e-12 * total) next.push_back(std::move(out));
        clip_to_inner_side(r, en, o, d);
      }
    }
    pieces.swap(next);
    if (pieces.empty()) return true;
  }
  double left = 0;
  for (const auto& r : pieces) left += signed_area(r, en);
  return left <= 1e-9 * total;
}

// The corner triangle a, b, cc (on the emitter plane), clipped to a convex emitter, is hidden
// from the new point (region_covered).
bool triangle_covered(const Ctx& c, const Vec3& a, const Vec3& b, const Vec3& cc) {
  const Emitter& em = c.scene.emitters[c.k];
  if (!convex_emitter(em)) return false;
  std::vector<Vec3> t =
      em.normal.dot((b - a).cross(cc - a)) > 0 ? std::vector<Vec3>{a, b, cc} : std::vector<Vec3>{a, cc, b};
  clip_to_emitter(t, em);
  return region_covered(c, t);
}

// L3 parallel to Lp (one of L1, L2) on the emitter plane from the new point: at the event the
// two coincide, and the strip between them, on one side of the other line, flips visibility
// along its whole length, up to lines the event does not name. No splice places it; the lists
// stay ("P0|") where the strip is not seen, which the caller checks on the crossing's result
// (parallel_strips_agree). False when the strip cannot be placed.
bool note_parallel_strip(const Ctx& c, const Work& w, const Triple& t, const Line& Lp) {
  if (!c.tracer || !c.receiver_normal) return false;
  const Emitter& em = c.scene.emitters[c.k];
  const Line& Lo = Lp == t.L1 ? t.L2 : t.L1;
  const auto eo = element_of(Lo, t.L3, *w.em);
  if (!eo) return false;
  bool ok = true;
  const Vec3 p12 = pos_new(c, t.e12), po = c.eval.position(c.k, *eo, c.qt, &ok);
  if (!ok) return false;
  double size = 0;
  for (const Vec3& v : em.vertices) size = std::max(size, (v - em.vertices[0]).norm());
  const Vec3 across = po - p12;
  // Thinner than the rays resolve (single-precision tracing's error there: a ray agreeing with
  // the lists by its rounding alone is not confirmed).
  if (!(across.norm() > std::max(1e-6 * size, 4 * c.tracer->point_error(p12).norm()))) return false;
  const Vec3 u = line_direction(c, t.L3, c.qt);
  if (!(u.norm() > 0)) return false;
  c.strips->push_back({p12 + 0.5 * across, u.normalized(), across});
  return true;
}

// Shadow rays to points along the middle of each strip left as it was agree with the result `r`
// at the new point (behind the receiver's horizon nothing is decided: the lists are not clipped
// by it). A ray that disagrees is decided again in double precision (segment_clear). A strip
// off the emitter's hull is not seen and agrees; one over it needs a sample that decides (inside
// the emitter, above the horizon, off the claimed boundary), along its middle or, where that
// runs off the emitter, along lines nearer its sides: a strip no ray reaches is not known to
// agree.
bool parallel_strips_agree(const Ctx& c, const FaceBackprojection& r) {
  if (c.strips->empty()) return true;
  const Emitter& em = c.scene.emitters[c.k];
  double size = 0;
  for (const Vec3& v : em.vertices) size = std::max(size, (v - em.vertices[0]).norm());
  BpScratch sc;
  c.eval.positions(r, c.qt, sc);
  const DropAxisFrame fr(em.normal);
  std::vector<std::vector<Vec2>> loops, outline(size_t(em.loops()));
  for (int k = 0; k < r.loops(); ++k) {
    loops.emplace_back();
    for (int i = r.loop_begin(k); i < r.loop_end[k]; ++i) loops.back().push_back(fr.to2(sc.pos[i]));
  }
  for (size_t k = 0; k < em.vertices.size(); ++k) outline[size_t(em.loop_of(int(k)))].push_back(fr.to2(em.vertices[k]));
  const Vec3 origin = c.qt + 1e-7 * c.scene.bounds().extent() * *c.receiver_normal;
  for (const Strip& st : *c.strips) {
    const Vec3 side = st.across - st.across.dot(st.u) * st.u;  // across, perpendicular to the strip
    const double width = side.norm();
    if (!(width > 0)) return false;
    const Vec3 n = side / width;
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    for (const Vec3& v : em.vertices) lo = std::min(lo, n.dot(v - st.mid)), hi = std::max(hi, n.dot(v - st.mid));
    // Off the emitter (up to rounding: one of its lines may be an emitter edge's).
    if (hi <= -0.5 * width + 1e-9 * size || lo >= 0.5 * width - 1e-9 * size) continue;
    int decided = 0;
    for (const double f : {0.0, -0.25, 0.25, -0.4375, 0.4375}) {
      const Vec3 mid = st.mid + f * width * n;
      for (int k = -56; k <= 56; ++k) {
        // Steps of the emitter's size / 16 out to twice its size, and halving steps from the
        // triple point down to 2^-24 of it (the part of the strip that changes may be short:
        // a drawer handle's end between a light edge and the horizon).
        const int a = std::abs(k);
        const double along = a <= 32 ? size * a / 16.0 : size * std::ldexp(1.0, -(a - 32));
        const Vec3 x = mid + (k < 0 ? -along : along) * st.u;
        if (point_in_loops(outline, fr.to2(x)) != PolygonSide::Inside) continue;
        if (!(c.receiver_normal->dot(x - origin) > 0)) continue;
        const PolygonSide claimed = loops.empty() ? PolygonSide::Outside : point_in_loops(loops, fr.to2(x));
        if (claimed == PolygonSide::Boundary) continue;
        const bool seen = !c.tracer->occluded(origin, x - origin, 0.0, 1.0 - 1e-9);
        if (seen != (claimed == PolygonSide::Inside) &&
            segment_clear(c.scene, *c.tracer, origin, x, c.tol, [](PolygonId) { return false; }) !=
                (claimed == PolygonSide::Inside))
          return false;
        ++decided;
      }
      if (decided > 0) break;
    }
    if (decided == 0) return false;
  }
  return true;
}

// Some boundary piece of the lists `w` (at the new point) properly crosses an edge of the
// triangle a, b, c, or a boundary vertex lies strictly inside it.
bool boundary_crosses_triangle(const Ctx& c, const Work& w, const Vec3& a, const Vec3& b, const Vec3& cc) {
  const Emitter& em = c.scene.emitters[c.k];
  const DropAxisFrame fr(em.normal);
  const std::array<Vec2, 3> tri{fr.to2(a), fr.to2(b), fr.to2(cc)};
  double size = 0;
  for (const Vec2& p : tri) size = std::max(size, (p - tri[0]).norm());
  const double tol = 1e-9 * size * size;
  auto orient = [](const Vec2& p, const Vec2& q, const Vec2& r) {
    return (q.x() - p.x()) * (r.y() - p.y()) - (q.y() - p.y()) * (r.x() - p.x());
  };
  const double sgn = orient(tri[0], tri[1], tri[2]) > 0 ? 1 : -1;
  for (size_t i = 0; i < w.el.size(); ++i) {
    if (!w.alive[i] || w.nxt[i] < 0) continue;
    const Vec2 p = fr.to2(pos_new(c, w.el[i])), q = fr.to2(pos_new(c, w.el[size_t(w.nxt[i])]));
    bool inside = true;
    for (int k = 0; k < 3 && inside; ++k) inside = sgn * orient(tri[k], tri[(k + 1) % 3], p) > tol;
    if (inside) return true;
    for (int k = 0; k < 3; ++k) {
      const Vec2 &u = tri[k], &v = tri[(k + 1) % 3];
      const double o1 = orient(u, v, p), o2 = orient(u, v, q), o3 = orient(p, q, u), o4 = orient(p, q, v);
      if (((o1 > tol && o2 < -tol) || (o1 < -tol && o2 > tol)) && ((o3 > tol && o4 < -tol) || (o3 < -tol && o4 > tol)))
        return true;
    }
  }
  return false;
}

// A scene line the event does not name, parallel on the emitter plane (from the new point) to
// one of the triangle's three lines, crosses the triangle a, b, c: it cuts off a part similar
// to the whole (a seat edge's projection parallel to the back's), and a witness point decides
// only one of the two parts (desk-chair's EEE triangle whose near part is seen, bounded by the
// parallel line, while its witness is hidden).
bool parallel_line_splits_triangle(const Ctx& c, const Triple& t, const Vec3& a, const Vec3& b, const Vec3& cc) {
  const Vec3& en = c.scene.emitters[c.k].normal;
  const std::array<Line, 3> ls{t.L1, t.L2, t.L3};
  if (std::any_of(ls.begin(), ls.end(), [](const Line& L) { return L.emitter || L.id < 0; })) return false;
  std::array<Vec3, 3> dir;
  for (size_t i = 0; i < 3; ++i) dir[i] = line_direction(c, ls[i], c.qt);
  const double size = std::max({(b - a).norm(), (cc - b).norm(), (a - cc).norm()});
  for (int e = 0; e < int(c.scene.edges.size()); ++e) {
    if (std::any_of(ls.begin(), ls.end(), [&](const Line& L) { return !L.emitter && L.id == e; })) continue;
    const Edge& ed = c.scene.edges[size_t(e)];
    const Vec3 n = (c.scene.vertices[ed.v0] - c.qt).cross(c.scene.vertices[ed.v1] - c.qt);
    const Vec3 u = n.cross(en);
    if (!(u.norm() > 0)) continue;
    bool parallel = false;
    for (const Vec3& d : dir)
      parallel = parallel || (d.norm() > 0 && std::abs(u.cross(d).dot(en)) <= 1e-9 * u.norm() * d.norm());
    if (!parallel) continue;
    // Its line on the emitter plane is where that plane through the new point meets it.
    const double tol = 1e-9 * n.norm() * size;
    int above = 0, below = 0;
    double nearest = std::numeric_limits<double>::infinity();
    for (const Vec3* x : {&a, &b, &cc}) {
      const double s = n.dot(*x - c.qt);
      above += s > tol, below += s < -tol;
      nearest = std::min(nearest, std::abs(s));
    }
    if ((above && below) || nearest <= n.norm() * size) return true;
  }
  return false;
}

// Nothing near the triple point: P5' (a notch into a boundary piece of L3) or P2' (a new
// visible corner triangle).
bool flip_none_present(const Ctx& c, Work& w, const Triple& t) {
  const Vec3& en = c.scene.emitters[c.k].normal;
  const Vec3 p13 = pos_new(c, t.e13), p23 = pos_new(c, t.e23);
  int X = -1;
  if (find_piece(c, w, t, p13, p23, &X)) {
    const int W = w.nxt[X];
    const double tx = t.d3.dot(pos_new(c, w.el[X]));
    const bool first13 = std::abs(t.d3.dot(p13) - tx) < std::abs(t.d3.dot(p23) - tx);
    const int a = w.add(first13 ? t.e13 : t.e23), b = w.add(t.e12), cc = w.add(first13 ? t.e23 : t.e13);
    w.link(X, a), w.link(a, b), w.link(b, cc), w.link(cc, W);
    *c.rule += "P5' ";
    return true;
  }
  const Vec3 p12 = pos_new(c, t.e12);
  double area = (p12 - p13).cross(p23 - p12).dot(en);  // loop e13 -> e12 -> e23
  if (c.closed_receiver >= 0) {
    // L3 parallel to L1 or L2 from the new point, on a closed receiver's plane: the triangle is
    // the strip between the two parallel lines up to the horizon, oriented by the crossing of
    // the other line with the horizon; the shadow rays along the strip decide whether it
    // appears (expand_horizon_strips notes it).
    bool ok13 = true, ok23 = true;
    c.eval.position(c.k, t.e13, c.qt, &ok13);
    c.eval.position(c.k, t.e23, c.qt, &ok23);
    if (!ok13 && !ok23) return false;
    if (!ok13 || !ok23) {
      const Line H{false, c.scene.polygons[size_t(c.closed_receiver)].edges[0]};
      // P5' into a piece of L3 one end of which is a collapsed strip's crossing (at infinity,
      // towards the horizon): the piece runs from L3's crossing with the horizon, and the other
      // crossing lies on it; the crossing at infinity goes next to that end.
      {
        bool okh = true;
        const double th = t.d3.dot(c.eval.position(c.k, *element_of(t.L3, H, *w.em), c.qt, &okh));
        const double td = t.d3.dot(ok13 ? p13 : p23);
        const BpElement& inf = ok13 ? t.e23 : t.e13;
        const BpElement& fin = ok13 ? t.e13 : t.e23;
        int X = -1, found = 0;
        bool inf_first = false;
        for (size_t x = 0; x < w.el.size() && okh; ++x) {
          if (!w.alive[x]) continue;
          const auto ol = w.out_line(int(x));
          if (!ol || !(*ol == t.L3)) continue;
          bool okx = true, okw = true;
          const Vec3 px = c.eval.position(c.k, w.el[x], c.qt, &okx);
          const Vec3 pw = c.eval.position(c.k, w.el[size_t(w.nxt[x])], c.qt, &okw);
          if (okx == okw) continue;
          const double tf = t.d3.dot(okx ? px : pw);
          if (!(std::min(th, tf) < td && td < std::max(th, tf))) continue;
          X = int(x), inf_first = !okx, ++found;
        }
        if (found == 1) {
          const int W = w.nxt[X];
          const int a = w.add(inf_first ? inf : fin), b = w.add(t.e12), cc = w.add(inf_first ? fin : inf);
          w.link(X, a), w.link(a, b), w.link(b, cc), w.link(cc, W);
          *c.rule += "P5' ";
          return true;
        }
      }
      bool ok = true;
      const Vec3 far = c.eval.position(c.k, *element_of(ok13 ? t.L2 : t.L1, H, *w.em), c.qt, &ok);
      if (!ok) return false;
      area = ok13 ? (p12 - p13).cross(far - p12).dot(en) : (p12 - far).cross(p23 - p12).dot(en);
      if (!(area != 0)) return false;
      const int a = w.add(area > 0 ? t.e13 : t.e23), b = w.add(t.e12), cc = w.add(area > 0 ? t.e23 : t.e13);
      w.link(a, b), w.link(b, cc), w.link(cc, a);
      *c.rule += "P2' ";
      return true;
    }
  }
  if (area == 0) return false;
  // The new triangle is the only part near the triple point that may be seen (the old lists show
  // none of it): it appears when it lies inside the emitter and nothing else hides it, else the
  // lists stay as they are (the triple point is hidden, or off the emitter).
  if (c.tracer) {
    const Emitter& em = c.scene.emitters[c.k];
    const Vec3 g = triangle_witness(em, p13, p12, p23, area > 0);
    const DropAxisFrame fr(em.normal);
    std::vector<std::vector<Vec2>> loops(size_t(em.loops()));
    for (size_t k = 0; k < em.vertices.size(); ++k) loops[size_t(em.loop_of(int(k)))].push_back(fr.to2(em.vertices[k]));
    bool seen = point_in_loops(loops, fr.to2(g)) == PolygonSide::Inside;
    // Where each line hides one half-plane of its own (no two scene lines of one vertex), the
    // visible cell near the triple point is the one on the visible side of all three: the six
    // sectors keep their visibility across the event and none is visible (none of the three
    // crossings is on the old lists), so the new triangle is seen exactly when it is that cell and
    // nothing else hides it. The side tests are exact where a shadow ray to a small triangle
    // grazes the two edges it passes between.
    const std::vector<Line> ls{t.L1, t.L2, t.L3};
    int sides[3];
    for (int i = 0; i < 3; ++i) sides[i] = visible_side(c, ls[size_t(i)], c.qt, g);
    const bool independent =
        lines_independent(c, t.L1, t.L2) && lines_independent(c, t.L1, t.L3) && lines_independent(c, t.L2, t.L3);
    if (independent && !(seen && sides[0] > 0 && sides[1] > 0 && sides[2] > 0)) {
      // The cell beside T' across L3 (two of its vertices, c13 and c23): visible there, it was
      // visible before the event too, at the corner c12, which the old lists do not show: c12 lies
      // far off (L1 and L2 nearly parallel, a strip between two parallel edges whose far part a
      // third blocker hides) and the strip's other end is bounded by lines this event does not
      // name. No rule.
      const Vec3 m = 0.5 * (p13 + p23), away = m - p12;
      const double an = away.norm();
      if (an > 0) {
        const Vec3 x = m + (0.5 * (p13 - p23).norm() / an) * away;
        bool in_cell = point_in_loops(loops, fr.to2(x)) == PolygonSide::Inside;
        for (int i = 0; i < 3 && in_cell; ++i) in_cell = visible_side(c, ls[size_t(i)], c.qt, x) > 0;
        if (in_cell && seen_past_lines(c, x, ls)) return false;
      }
    }
    if (seen && sides[0] && sides[1] && sides[2] && independent)
      seen = sides[0] > 0 && sides[1] > 0 && sides[2] > 0 && seen_past_lines(c, g, ls);
    else {
      // Two lines of one vertex (Fig. 8, 9a): a shadow ray to the triangle's centroid.
      const Vec3 gc = (p12 + p13 + p23) / 3.0;
      seen = point_in_loops(loops, fr.to2(gc)) == PolygonSide::Inside &&
             !c.tracer->occluded(c.qt, gc - c.qt, 1e-7, 1.0 - 1e-9);
    }
    if (!seen) {
      // One of the three lines parallel to another on the emitter plane from the new point (an
      // edge parallel to an emitter edge, or to another edge, both parallel to that plane):
      // their crossing is at infinity, so the triangle above was not one; the lists stay only
      // where the strip between the two parallel lines is not seen either.
      bool ok13 = true, ok23 = true;
      c.eval.position(c.k, t.e13, c.qt, &ok13);
      c.eval.position(c.k, t.e23, c.qt, &ok23);
      if (!ok13 || !ok23) {
        if (!ok13 && !ok23) return false;
        if (!note_parallel_strip(c, w, t, ok13 ? t.L2 : t.L1)) return false;
        *c.rule += "P0| ";
        return true;
      }
      // The lists stay only where the region's boundary keeps out of the triangle: a boundary
      // piece crossing it (the triangle straddling a corner of the region, cut there by a line
      // the event does not name) means part of it is in the region, so it is not all hidden.
      if (boundary_crosses_triangle(c, w, p13, p12, p23)) return false;
      if (parallel_line_splits_triangle(c, t, p13, p12, p23)) {
        // The witness decides one part of the triangle only; the lists stay where the scene's
        // polygons cover all of it ("P0x").
        if (!triangle_covered(c, p13, p12, p23)) return false;
        *c.rule += "P0x ";
        return true;
      }
      *c.rule += "P0 ";
      return true;
    }
  }
  const int a = w.add(area > 0 ? t.e13 : t.e23), b = w.add(t.e12), cc = w.add(area > 0 ? t.e23 : t.e13);
  w.link(a, b), w.link(b, cc), w.link(cc, a);
  *c.rule += "P2' ";
  return true;
}

bool horizon_line(const Ctx& c, const Line& l);

// Seen from the receiver's plane every scene edge in it projects onto one line, the horizon: a
// generator naming one in-plane edge names the horizon, which the lists may call by another
// in-plane edge (the name the explicit computation or an earlier crossing gave it). The lists'
// one name for it, when they name it once and not as L.
Line horizon_as_named(const Ctx& c, const Work& w, const Line& L) {
  if (!horizon_line(c, L)) return L;
  std::optional<Line> named;
  for (size_t i = 0; i < w.el.size(); ++i) {
    if (!w.alive[i]) continue;
    for (const Line& l : lines_of(w.el[i], *w.em)) {
      if (l == L) return L;
      if (!horizon_line(c, l)) continue;
      if (named && !(*named == l)) return L;  // two names: which one is meant is not known
      named = l;
    }
  }
  return named ? *named : L;
}

// One triple-point flip: L3 sweeps over the corner L1 x L2. Returns false when no splice applies.
bool flip(const Ctx& c, Work& w, const Line& L1, const Line& L2, const Line& L3) {
  const Emitter& m = *w.em;
  const auto e12 = element_of(L1, L2, m), e13 = element_of(L1, L3, m), e23 = element_of(L2, L3, m);
  if (!e12 || !e13 || !e23) return false;
  Triple t{L1, L2, L3, *e12, *e13, *e23, -1, -1, -1, Vec3::Zero()};
  t.i12 = w.find(t.e12), t.i13 = w.find(t.e13), t.i23 = w.find(t.e23);
  {
    // Fewer of the three elements under the generator's names than under the lists' one name
    // for the receiver's horizon (another in-plane edge): the triple point is the same under
    // either name, and the splice must find its elements (a chair part's side face: E_eEE
    // (E, e991, x) where the lists name the horizon e986; P0 kept the lists and lost the corner
    // E|x -> e991|x).
    const Line N1 = horizon_as_named(c, w, L1), N2 = horizon_as_named(c, w, L2), N3 = horizon_as_named(c, w, L3);
    if (!(N1 == L1 && N2 == L2 && N3 == L3)) {
      const auto n12 = element_of(N1, N2, m), n13 = element_of(N1, N3, m), n23 = element_of(N2, N3, m);
      const int before = (t.i12 >= 0) + (t.i13 >= 0) + (t.i23 >= 0);
      if (n12 && n13 && n23 && (w.find(*n12) >= 0) + (w.find(*n13) >= 0) + (w.find(*n23) >= 0) > before) {
        *c.rule += "Hg ";
        return flip(c, w, N1, N2, N3);
      }
    }
  }
  t.d3 = line_direction(c, L3, c.qt);
  if (t.i12 >= 0) return flip_at_corner(c, w, t);
  if (t.i13 >= 0 && t.i23 >= 0) return flip_two_crossings(c, w, t);
  if (t.i13 >= 0 || t.i23 >= 0) return flip_one_crossing(c, w, t);
  return flip_none_present(c, w, t);
}

// The lines of a scene-vertex corner: the two edges at v that bound the blocker there, taken
// from the old lists when they show it, else the silhouette at the new point.
bool vertex_corner(const Ctx& c, const Work& w, int v, const Line& L3, Line& L1, Line& L2) {
  if (v < 0 || v >= int(c.adj.vertex_edges.size())) return false;
  const auto& at_v = c.adj.vertex_edges[v];
  const auto under = resting_on(c, v);
  auto incident = [&](int line) {
    return line >= 0 && (std::find(at_v.begin(), at_v.end(), line) != at_v.end() ||
                         std::find(under.begin(), under.end(), line) != under.end());
  };
  std::vector<int> found;
  auto note = [&](int e) {
    if (std::find(found.begin(), found.end(), e) == found.end()) found.push_back(e);
  };
  for (size_t i = 0; i < w.el.size(); ++i) {
    if (!w.alive[i]) continue;
    const auto ls = lines_of(w.el[i], *w.em);
    if (!ls[0].emitter && !ls[1].emitter && incident(ls[0].id) && incident(ls[1].id)) {
      L1 = ls[0], L2 = ls[1];
      return true;  // the corner itself
    }
    for (int s = 0; s < 2; ++s)
      if (ls[s] == L3 && !ls[1 - s].emitter && incident(ls[1 - s].id)) note(ls[1 - s].id);
  }
  if (found.size() != 2) {
    const std::vector<int> sil = corner_silhouette(c, v, c.qt);
    for (int e : found)
      if (std::find(sil.begin(), sil.end(), e) == sil.end()) return false;
    for (int e : sil) note(e);
  }
  if (found.size() != 2) return false;
  L1 = Line{false, found[0]}, L2 = Line{false, found[1]};
  return true;
}

// The outline of the face seen edge-on: the polygons of its object joined to it through shared
// edges and lying in its plane (a triangulated quad is one face here: its diagonal is no
// silhouette), as one cycle of vertices; edges[i] joins vertices[i] and vertices[i + 1]. `root`
// is the smallest polygon id of the patch (coincident generators of one patch are one crossing).
struct Outline {
  std::vector<VertexId> vertices;
  std::vector<EdgeId> edges;
  PolygonId root = -1;
};

bool coplanar_outline(const Scene& scene, PolygonId face, double tol, Outline& out) {
  if (face < 0 || face >= PolygonId(scene.polygons.size())) return false;
  const Polygon& F = scene.polygons[face];
  std::vector<PolygonId> patch = {face};
  for (size_t i = 0; i < patch.size(); ++i)
    for (EdgeId e : scene.polygons[patch[i]].edges)
      for (PolygonId q : scene.edges[e].polygons) {
        const Polygon& Q = scene.polygons[q];
        if (std::find(patch.begin(), patch.end(), q) != patch.end() || Q.object != F.object) continue;
        if (!(Q.normal.dot(F.normal) > 1 - 1e-12) || !(std::abs(Q.offset - F.offset) <= tol)) continue;
        patch.push_back(q);
      }
  out.root = *std::min_element(patch.begin(), patch.end());
  out.vertices.clear(), out.edges.clear();
  if (patch.size() == 1) {
    out.vertices = F.vertices, out.edges = F.edges;
    return true;
  }
  // Boundary edges (in one polygon of the patch), directed as the polygons run.
  std::vector<std::array<int, 3>> bnd;  // from, to, edge
  for (PolygonId p : patch) {
    const Polygon& P = scene.polygons[p];
    const int n = int(P.vertices.size());
    for (int k = 0; k < n; ++k) {
      int uses = 0;
      for (PolygonId q : scene.edges[P.edges[k]].polygons)
        uses += std::find(patch.begin(), patch.end(), q) != patch.end();
      if (uses == 1) bnd.push_back({P.vertices[k], P.vertices[(k + 1) % n], P.edges[k]});
    }
  }
  if (bnd.size() < 3) return false;
  int at = bnd[0][0];
  for (size_t steps = 0; steps < bnd.size(); ++steps) {
    int next = -1;
    for (size_t i = 0; i < bnd.size(); ++i)
      if (bnd[i][0] == at) {
        if (next >= 0) return false;  // not one simple cycle
        next = int(i);
      }
    if (next < 0) return false;
    out.vertices.push_back(at);
    out.edges.push_back(bnd[next][2]);
    at = bnd[next][1];
  }
  return at == bnd[0][0];
}

// Across the plane of a blocker face F seen edge-on (a non-emitter EV surface with ids[2] = F,
// NOTES §1). On the plane every vertex of F projects onto one line, so F's projection F'
// collapses to a segment and reappears mirrored: not a triple point. Near that line the visible
// region is bounded by the chain of F' facing it, and crossing the plane swaps F''s two chains
// (between its extreme vertices). So each run of the boundary along F's edges — entered along a
// line x, left along a line y — is replaced by the walk around F' at the new point with F' on
// its right (the visible region on the left): from x's first crossing with F' (seen from the
// element before the run) to the first crossing with y after it. A line at a vertex of F meets
// F' at that vertex. A loop made of F's vertices alone (F' a hole) becomes F' walked clockwise.
bool cross_face_plane(const Ctx& c, Work& w, PolygonId face) {
  Outline F;
  if (!coplanar_outline(c.scene, face, c.tol, F)) return false;
  const int n = int(F.vertices.size());
  const Emitter& em = c.scene.emitters[c.k];
  const Emitter& m = *w.em;
  auto edge_index = [&](const std::optional<Line>& L) {
    if (!L || L->emitter || L->id < 0) return -1;
    for (int k = 0; k < n; ++k)
      if (F.edges[k] == L->id) return k;
    return -1;
  };
  // F' at the new point, and the walk direction that keeps F' on the right. Only the part of F
  // in front of the new point's level (the plane through it parallel to the emitter's) is seen
  // toward the emitter: F is clipped there (an object resting on the receiver, F a side face
  // standing on it, its bottom edge a D0 line; a chair's leg sloping down past the point). An
  // edge running to that level projects to a ray along x - q (x its point at the level), taken
  // as a segment to a point 1e6 emitter sizes along it; the clipped part, between two such
  // points, is at infinity: no line crosses it and no walk follows it. The corners of F' are
  // cp (cv: F's vertex index, -1 at infinity), ce[k] the index in F of the edge from corner k to
  // corner k + 1 (-1 at infinity).
  const double h = em.offset - em.normal.dot(c.qt);
  if (!(std::abs(h) > c.tol)) return false;
  double size = 0;
  for (const Vec3& v : em.vertices) size = std::max(size, (v - em.vertices[0]).norm());
  std::vector<double> den(static_cast<size_t>(n));
  std::vector<char> front(static_cast<size_t>(n));
  for (int i = 0; i < n; ++i) {
    den[size_t(i)] = em.normal.dot(c.scene.vertices[F.vertices[i]] - c.qt);
    front[size_t(i)] = std::abs(den[size_t(i)]) > c.tol && den[size_t(i)] * h > 0;
  }
  auto project = [&](int i) {
    const Vec3 v = c.scene.vertices[F.vertices[i]];
    return Vec3(c.qt + (h / den[size_t(i)]) * (v - c.qt));
  };
  // The far end of the ray from front vertex i's projection along the edge to vertex j.
  auto far_end = [&](int i, int j) -> std::optional<Vec3> {
    const Vec3 a = c.scene.vertices[F.vertices[i]], b = c.scene.vertices[F.vertices[j]];
    const double t = std::abs(den[size_t(j)]) <= c.tol ? 1.0 : den[size_t(i)] / (den[size_t(i)] - den[size_t(j)]);
    Vec3 d = a + t * (b - a) - c.qt;
    d -= em.normal * em.normal.dot(d);
    if (!(d.norm() > 0)) return std::nullopt;
    return project(i) + (1e6 * size / d.norm()) * d;
  };
  std::vector<Vec3> fp;
  std::vector<int> cv, ce;
  bool any_far = false;
  for (int i = 0; i < n; ++i) {
    const int j = (i + 1) % n;
    if (!front[size_t(i)] && !front[size_t(j)]) continue;
    Vec3 ps, pe;
    int vs = i, ve = j;
    if (front[size_t(i)] && front[size_t(j)]) {
      ps = project(i), pe = project(j);
    } else if (front[size_t(i)]) {
      const auto f = far_end(i, j);
      if (!f) return false;
      ps = project(i), pe = *f, ve = -1;
    } else {
      const auto f = far_end(j, i);
      if (!f) return false;
      ps = *f, pe = project(j), vs = -1;
    }
    any_far = any_far || vs < 0 || ve < 0;
    if (fp.empty() || vs < 0 || cv.back() != vs) fp.push_back(ps), cv.push_back(vs), ce.push_back(-1);
    ce.back() = i;
    fp.push_back(pe), cv.push_back(ve), ce.push_back(-1);
  }
  if (fp.size() < 3) return false;
  if (cv.back() >= 0 && cv.back() == cv.front()) fp.pop_back(), cv.pop_back(), ce.pop_back();
  const int nc = int(fp.size());
  for (int i = 0; i < nc; ++i)
    if (!fp[i].allFinite()) return false;
  double area = 0;
  for (int i = 0; i < nc; ++i) area += fp[i].cross(fp[(i + 1) % nc]).dot(em.normal);
  if (!(area != 0)) return false;
  const int dir = area > 0 ? -1 : 1;
  // Walking clipped edge k in direction dir: from corner a(k) to corner b(k).
  auto from_vertex = [&](int k) { return dir > 0 ? k : (k + 1) % nc; };
  auto to_vertex = [&](int k) { return dir > 0 ? (k + 1) % nc : k; };
  auto next_edge = [&](int k) { return (k + dir + nc) % nc; };
  // The corner of F' at an end of L's edge (-1: none; -2: the end lies behind the level).
  auto incident_vertex = [&](const Line& L) {
    if (L.emitter || L.id < 0) return -1;
    const Edge& e = c.scene.edges[L.id];
    for (int i = 0; i < n; ++i)
      if (F.vertices[i] == e.v0 || F.vertices[i] == e.v1) {
        for (int k = 0; k < nc; ++k)
          if (cv[k] == i) return k;
        return -2;
      }
    return -1;
  };
  // Walk parameter in [0, 1] along clipped edge k of the crossing of line L with it, or nullopt.
  auto crossing = [&](const Line& L, int k) -> std::optional<double> {
    if (ce[k] < 0) return std::nullopt;
    const auto el = element_of(L, Line{false, F.edges[ce[k]]}, m);
    if (!el) return std::nullopt;
    bool ok = true;
    const Vec3 x = c.eval.position(c.k, *el, c.qt, &ok);
    if (!ok) return std::nullopt;
    const Vec3 a = fp[from_vertex(k)], d = fp[to_vertex(k)] - a;
    const double u = (x - a).dot(d) / d.squaredNorm();
    if (!(u >= -1e-9 && u <= 1 + 1e-9)) return std::nullopt;
    return u;
  };
  // The corner between clipped edges k and k2 (a vertex of F, both edges F's).
  auto vertex_element = [&](int k, int k2) {
    return BpElement::scene_edge_scene_edge(F.edges[ce[k]], F.edges[ce[k2]]);
  };

  // The runs along F's edges, read before any change.
  struct Run {
    std::vector<int> els;
    int X, Y;
    Line x, y;
  };
  std::vector<Run> runs;
  std::vector<char> in_run(w.el.size(), 0);
  for (size_t i = 0; i < w.el.size(); ++i) {
    if (!w.alive[i] || in_run[i]) continue;
    if (edge_index(w.out_line(int(i))) < 0 || edge_index(w.in_line(int(i))) >= 0) continue;
    Run r;
    int j = int(i);
    r.els.push_back(j);
    while (edge_index(w.out_line(j)) >= 0) {
      j = w.nxt[j];
      if (j == int(i) || int(r.els.size()) > int(w.el.size())) return false;
      r.els.push_back(j);
    }
    const auto x = w.in_line(r.els.front()), y = w.out_line(r.els.back());
    if (!x || !y) return false;
    r.x = *x, r.y = *y, r.X = w.prv[r.els.front()], r.Y = w.nxt[r.els.back()];
    for (int e : r.els) in_run[e] = 1;
    runs.push_back(std::move(r));
  }
  // Loops of F's vertices alone.
  std::vector<int> whole_loops;
  for (size_t i = 0; i < w.el.size(); ++i) {
    if (!w.alive[i] || in_run[i] || edge_index(w.out_line(int(i))) < 0) continue;
    for (int j = int(i);;) {
      in_run[j] = 1;
      if (edge_index(w.out_line(j)) < 0) return false;
      j = w.nxt[j];
      if (j == int(i)) break;
    }
    whole_loops.push_back(int(i));
  }
  if (runs.empty() && whole_loops.empty()) {  // F shows in neither list: hidden, or off the emitter
    // ... unless another face of the same plane, crossed here too, uncovered it: the caller
    // checks that F' stays outside the resulting region (projection_overlaps).
    c.absent_faces->push_back(face);
    *c.rule += "F0 ";
    return true;
  }

  for (const Run& r : runs) {
    std::vector<BpElement> chain;
    // Entry: where x meets F'.
    int k = -1;
    double u = 0;
    const int vx = incident_vertex(r.x);
    if (vx == -2) return false;
    if (vx >= 0) {
      k = dir > 0 ? vx : (vx + nc - 1) % nc;
    } else {
      const Vec3 px = pos_new(c, w.el[r.X]);
      double best = 0;
      for (int e = 0; e < nc; ++e) {
        const auto t = crossing(r.x, e);
        if (!t) continue;
        const double dist = (pos_new(c, *element_of(r.x, Line{false, F.edges[ce[e]]}, m)) - px).norm();
        if (k < 0 || dist < best) k = e, u = *t, best = dist;
      }
      if (k < 0) return false;
    }
    if (ce[k] < 0) return false;
    chain.push_back(*element_of(r.x, Line{false, F.edges[ce[k]]}, m));
    // Walk until y.
    const int vy = incident_vertex(r.y);
    if (vy == -2) return false;
    for (int steps = 0;; ++steps) {
      if (steps > nc) return false;
      if (vy >= 0 ? to_vertex(k) == vy : [&] {
            const auto t = crossing(r.y, k);
            return t && *t > u;
          }()) {
        chain.push_back(*element_of(Line{false, F.edges[ce[k]]}, r.y, m));
        break;
      }
      const int k2 = next_edge(k);
      if (ce[k2] < 0) return false;
      chain.push_back(vertex_element(k, k2));
      k = k2, u = 0;
    }
    for (int e : r.els) w.kill(e);
    int prev = r.X;
    for (const BpElement& e : chain) {
      const int a = w.add(e);
      w.link(prev, a);
      prev = a;
    }
    w.link(prev, r.Y);
  }
  if (any_far && !whole_loops.empty()) return false;
  for (int s : whole_loops) {
    for (int j = s;;) {
      w.kill(j);
      j = w.nxt[j];
      if (j == s) break;
    }
    int first = -1, prev = -1;
    for (int i = 0, k = 0; i < nc; ++i, k = next_edge(k)) {
      const int a = w.add(vertex_element(k, next_edge(k)));
      if (prev >= 0) w.link(prev, a);
      if (first < 0) first = a;
      prev = a;
    }
    w.link(prev, first);
  }
  *c.rule += "F ";
  return true;
}

// Two boundary pieces on one line running opposite ways, the second's span inside the first's
// (at the new point), bound a region of zero width between them: a splice (as in P3) removes
// it, merging the two loops or splitting one. Splices applied one triple point at a time can
// leave this where several events happen at once — a blocker edge parallel to an emitter edge
// reaching it (its two vertices cross together): the notch appears as a hole touching the
// emitter edge. The explicit computation never gives such a pair, so the merged form is the
// canonical one.
void merge_opposite_pieces(const Ctx& c, Work& w) {
  for (bool changed = true; changed;) {
    changed = false;
    for (size_t x = 0; x < w.el.size() && !changed; ++x) {
      if (!w.alive[x]) continue;
      const auto L = w.out_line(int(x));
      if (!L) continue;
      const int y = w.nxt[x];
      const Vec3 d = line_direction(c, *L, c.qt);
      const double tx = d.dot(pos_new(c, w.el[x])), ty = d.dot(pos_new(c, w.el[y]));
      const double len = std::abs(ty - tx);
      if (!(len > 0)) continue;
      const double sgn = ty > tx ? 1 : -1;
      for (size_t z = 0; z < w.el.size() && !changed; ++z) {
        if (!w.alive[z] || z == x || int(z) == y) continue;
        const auto Lz = w.out_line(int(z));
        if (!Lz || !(*Lz == *L)) continue;
        const int zw = w.nxt[z];
        if (zw == int(x)) continue;
        // In x's direction: x < W <= Z < Y, strictly inside x's span.
        const double tz = sgn * (d.dot(pos_new(c, w.el[z])) - tx), tw = sgn * (d.dot(pos_new(c, w.el[zw])) - tx);
        const double eps = 1e-9 * len;
        if (!(tw > eps && tz >= tw && tz < sgn * (ty - tx) - eps)) continue;
        w.link(int(x), zw);
        w.link(int(z), y);
        *c.rule += "M ";
        changed = true;
      }
    }
  }
}

// Whether the projection of face `face` (its coplanar patch) through the new point overlaps
// the interior of the visible region `r` there. A face seen edge-on that the old lists did not
// show (F0) keeps out of the new region unless another face of its plane, crossed at the same
// edge, uncovered it (coplanar faces of different objects: flush drawer fronts, slats); then
// its walk is not derived here and the crossing falls back.
bool projection_overlaps(const Ctx& c, PolygonId face, const FaceBackprojection& r) {
  Outline F;
  if (!coplanar_outline(c.scene, face, c.tol, F)) return true;
  const Emitter& em = c.scene.emitters[c.k];
  const DropAxisFrame fr(em.normal);
  double size = 0;
  for (const Vec3& v : em.vertices) size = std::max(size, (v - em.vertices[0]).norm());
  const double eps = 1e-9 * size;
  std::vector<Vec2> fp;
  bool blocker = false;
  for (VertexId v : F.vertices) {
    const Vec3 p = c.scene.vertices[v];
    const double den = em.normal.dot(p - c.qt), s = (em.offset - em.normal.dot(c.qt)) / den;
    if (!(s > 0) || !std::isfinite(s)) return true;  // behind the point: unbounded projection
    blocker |= s > 1;
    fp.push_back(fr.to2(c.qt + s * (p - c.qt)));
  }
  if (!blocker) return false;  // beyond the emitter's plane: hides nothing
  BpScratch sc;
  c.eval.positions(r, c.qt, sc);
  std::vector<std::vector<Vec2>> loops;
  for (int k = 0; k < r.loops(); ++k) {
    loops.emplace_back();
    for (int i = r.loop_begin(k); i < r.loop_end[k]; ++i) loops.back().push_back(fr.to2(sc.pos[i]));
  }
  auto dist_to = [](const std::vector<Vec2>& loop, const Vec2& p) {
    double best = std::numeric_limits<double>::infinity();
    for (size_t i = 0; i < loop.size(); ++i) {
      const Vec2 &a = loop[i], &b = loop[(i + 1) % loop.size()], d = b - a;
      const double t = std::clamp((p - a).dot(d) / std::max(d.squaredNorm(), 1e-300), 0.0, 1.0);
      best = std::min(best, (p - (a + t * d)).norm());
    }
    return best;
  };
  auto far_from_region = [&](const Vec2& p) {
    for (const auto& l : loops)
      if (dist_to(l, p) <= eps) return false;
    return true;
  };
  for (const Vec2& p : fp)
    if (point_in_loops(loops, p) == PolygonSide::Inside && far_from_region(p)) return true;
  for (const auto& l : loops)
    for (const Vec2& p : l)
      if (point_in_polygon(fp, p) == PolygonSide::Inside && dist_to(fp, p) > eps) return true;
  auto orient = [](const Vec2& a, const Vec2& b, const Vec2& q) {
    return (b.x() - a.x()) * (q.y() - a.y()) - (b.y() - a.y()) * (q.x() - a.x());
  };
  const double tol = eps * size;
  for (size_t i = 0; i < fp.size(); ++i) {
    const Vec2 &a = fp[i], &b = fp[(i + 1) % fp.size()];
    for (const auto& l : loops)
      for (size_t j = 0; j < l.size(); ++j) {
        const Vec2 &p = l[j], &q = l[(j + 1) % l.size()];
        const double o1 = orient(a, b, p), o2 = orient(a, b, q), o3 = orient(p, q, a), o4 = orient(p, q, b);
        if (((o1 > tol && o2 < -tol) || (o1 < -tol && o2 > tol)) &&
            ((o3 > tol && o4 < -tol) || (o3 < -tol && o4 > tol)))
          return true;
      }
  }
  return false;
}

// ---- A scene edge parallel to an emitter edge (NOTES §2: not a triple point) ----
// Where scene edge e is parallel to emitter edge E (axis-aligned scenes: a desk's edge under a
// light's edge), e' stays parallel to E from every point, and the surface where e' meets E's
// line holds every triple point along it at once: (E, e, x) for each line x crossing there
// (E_eEE), E's end vertices (Fig. 7) and e's end vertices (Fig. 8) — one mesh edge with all of
// them as generators. Near the line, visibility is "inside the emitter" (one side of E) and
// "not behind e's blocker" (one side of e'). Two cases:
//   the two sides face the same way: the boundary runs along whichever line is nearer and
//     switches from one to the other — every triple point's element is renamed, E|x <-> e|x,
//     V <-> E_adj|e, w = e|f <-> E|f (simultaneously);
//   they face each other: the strip between E and e' is visible on one side of the event
//     (bounded across by the lines x, or an emitter vertex's other edge) and nothing is on the
//     other: strip loops (every element on E or e) vanish, or appear where a shadow ray to the
//     strip's middle sees it between two consecutive triple points.
struct ParallelGroup {
  int E = -1, e = -1;
  std::vector<int> xs;       // scene lines x of the (E, e, x) triple points
  std::vector<int> vs;       // emitter vertices on E that are triple points (Fig. 7 with e)
  std::vector<VertexId> ws;  // e's end vertices that are triple points (Fig. 8 with E)
};

bool edge_parallel_to(const Ctx& c, int edge, int E) {
  if (edge < 0 || edge >= int(c.scene.edges.size())) return false;
  const Emitter& em = c.scene.emitters[c.k];
  const Edge& ed = c.scene.edges[edge];
  const Vec3 a = (c.scene.vertices[ed.v1] - c.scene.vertices[ed.v0]).normalized();
  const Vec3 b = (em.vertices[size_t(em.next(E))] - em.vertices[E]).normalized();
  return a.cross(b).norm() <= 1e-9;
}

// Scene edge `edge` and emitter edge E have exactly parallel directions (their cross product
// rounds to zero: axis-aligned scenes), not only up to rounding.
bool parallel_exactly(const Ctx& c, int edge, int E) {
  const Emitter& em = c.scene.emitters[c.k];
  const Edge& ed = c.scene.edges[size_t(edge)];
  const Vec3 a = c.scene.vertices[ed.v1] - c.scene.vertices[ed.v0];
  const Vec3 b = em.vertices[size_t(em.next(E))] - em.vertices[E];
  return a.cross(b).squaredNorm() == 0;
}

// The generators as one parallel event, when every one of them is part of it and at least one
// names e (an E_eEE or Fig. 7 generator; Fig. 8 pairs alone are the merge's case).
bool parallel_group(const Ctx& c, const std::vector<Generator>& g, ParallelGroup& p) {
  const Emitter& m = c.scene.emitters[c.k];
  for (const Generator& x : g) {
    if (x.type == SurfaceType::EeEE) {
      for (int i = 1; i <= 2; ++i)
        if (edge_parallel_to(c, x.ids[i], x.ids[0])) p.E = x.ids[0], p.e = x.ids[i];
    } else if (x.type == SurfaceType::EmitterVertexEdge) {
      for (int E : {m.prev(x.ids[0]), x.ids[0]})
        if (edge_parallel_to(c, x.ids[1], E)) p.E = E, p.e = x.ids[1];
    }
    if (p.e >= 0) break;
  }
  if (p.e < 0) return false;
  const Edge& ed = c.scene.edges[p.e];
  for (const Generator& x : g) {
    if (x.type == SurfaceType::EeEE && x.ids[0] == p.E && (x.ids[1] == p.e || x.ids[2] == p.e)) {
      const int y = x.ids[1] == p.e ? x.ids[2] : x.ids[1];
      if (edge_parallel_to(c, y, p.E)) return false;  // two parallel edges: not one event
      p.xs.push_back(y);
    } else if (x.type == SurfaceType::EmitterVertexEdge && x.ids[1] == p.e &&
               (x.ids[0] == p.E || x.ids[0] == m.next(p.E))) {
      p.vs.push_back(x.ids[0]);
    } else if (x.type == SurfaceType::EmitterEdgeVertex && x.ids[0] == p.E &&
               (x.ids[1] == int(ed.v0) || x.ids[1] == int(ed.v1))) {
      p.ws.push_back(x.ids[1]);
    } else {
      return false;
    }
  }
  return true;
}

bool cross_parallel(const Ctx& c, Work& w, const ParallelGroup& p) {
  const Emitter& em = c.scene.emitters[c.k];
  const Emitter& m = *w.em;
  const Line LE{true, p.E}, Le{false, p.e};
  const Edge& ed = c.scene.edges[p.e];
  auto at_w = [&](int f) {  // f is an edge other than e at one of e's end vertices in the group
    if (f < 0 || f == p.e || f >= int(c.scene.edges.size())) return false;
    const Edge& fe = c.scene.edges[f];
    for (VertexId v : p.ws)
      if (fe.v0 == v || fe.v1 == v) return true;
    return false;
  };
  auto has = [](const auto& v, int x) { return std::find(v.begin(), v.end(), x) != v.end(); };
  // The renamed element of a triple point of the group, if `el` is one.
  auto renamed = [&](const BpElement& el) -> std::optional<BpElement> {
    const auto ls = lines_of(el, m);
    for (int s = 0; s < 2; ++s) {
      const Line &a = ls[s], &y = ls[1 - s];
      if (a == LE && !y.emitter && (has(p.xs, y.id) || at_w(y.id))) return element_of(Le, y, m);
      if (a == Le && !y.emitter && (has(p.xs, y.id) || at_w(y.id))) return element_of(LE, y, m);
      if (a == LE && y.emitter) {  // an emitter vertex at an end of E
        const int v = y.id == m.next(p.E) ? y.id : p.E;
        if (has(p.vs, v)) return element_of(Le, y, m);
      }
      if (a == Le && y.emitter && y.id != p.E) {  // E_adj|e back to the emitter vertex
        const int v = y.id == m.next(p.E) ? y.id : p.E;
        if (has(p.vs, v)) return element_of(LE, y, m);
      }
    }
    return std::nullopt;
  };
  // Which way each constraint faces at the new point: the emitter's inside is left of E; e's
  // blocker lies on one side of e' (the projections of its polygons' other vertices).
  const Vec3 dE = em.vertices[size_t(em.next(p.E))] - em.vertices[p.E];
  const Vec3 inward = em.normal.cross(dE);
  auto project = [&](const Vec3& v, Vec3& out) {
    const double den = em.normal.dot(v - c.qt), s = (em.offset - em.normal.dot(c.qt)) / den;
    if (!(s > 0) || !std::isfinite(s)) return false;
    out = c.qt + s * (v - c.qt);
    return true;
  };
  Vec3 w0, w1;
  if (!project(c.scene.vertices[ed.v0], w0) || !project(c.scene.vertices[ed.v1], w1)) return false;
  int blocked_side = 0;  // +1: e's blocker lies on the inward side of e'
  for (PolygonId pid : ed.polygons)
    for (VertexId v : c.scene.polygons[pid].vertices) {
      if (v == ed.v0 || v == ed.v1) continue;
      Vec3 x;
      if (!project(c.scene.vertices[v], x)) return false;
      const double side = inward.dot(x - w0);
      if (std::abs(side) <= c.tol) continue;
      const int sg = side > 0 ? 1 : -1;
      if (blocked_side != 0 && blocked_side != sg) return false;  // e is no silhouette edge here
      blocked_side = sg;
    }
  if (blocked_side == 0) return false;
  if (blocked_side < 0) {  // both constraints face away from the inside: the boundary switches line
    // Where e' ends inside E's piece at a vertex w of the group (Fig. 8 (E, w) on the same edge),
    // the boundary that runs along e' leaves it at w' and goes back to E along the other
    // silhouette edge f at w: X -> E|f -> f|e -> Y, X on E and Y on e' (or the mirror image).
    // Where E becomes the inner line, that turn goes (X -> Y, Y renamed onto E); where e' does, it
    // appears (below). Renaming alone swapped the turn's two elements, or left X -> Y with no
    // line in common (a rotated desk's handle edge beside a light edge, an end of it at once).
    if (p.ws.size() == 1)
      for (EdgeId f : c.adj.vertex_edges[size_t(p.ws[0])]) {
        if (int(f) == p.e) continue;
        const Line Lf{false, int(f)};
        const int ia = w.find(*element_of(LE, Lf, m)), ib = w.find(*element_of(Lf, Le, m));
        if (ia < 0 || ib < 0) continue;
        const int first = w.nxt[ia] == ib ? ia : w.nxt[ib] == ia ? ib : -1;
        if (first < 0) return false;
        const int second = w.nxt[first], X = w.prv[first], Y = w.nxt[second];
        if (X == second || Y == first) return false;
        w.kill(first), w.kill(second);
        w.link(X, Y);
        *c.rule += "Sw- ";
        break;
      }
    std::vector<std::pair<int, BpElement>> sub;
    for (size_t i = 0; i < w.el.size(); ++i)
      if (w.alive[i])
        if (const auto r = renamed(w.el[i])) sub.push_back({int(i), *r});
    for (auto& [i, r] : sub) w.el[i] = r;
    // A piece between a renamed crossing and the same crossing already there shrank to a point
    // at the event (a blocker corner reaching E): X -> c -> c -> Y becomes X -> Y where X and
    // Y share c's line on both sides, else X -> c -> Y.
    for (bool changed = true; changed;) {
      changed = false;
      for (size_t i = 0; i < w.el.size() && !changed; ++i) {
        if (!w.alive[i]) continue;
        const int r = w.join_repeat(int(i));
        if (r < 0) return false;
        changed = r > 0;
      }
    }
    // The turn at w' appearing: a piece along E (X) that now ends on e' (Y) turns at w'.
    for (size_t i = 0; i < w.el.size(); ++i) {
      if (!w.alive[i] || w.shared(int(i), w.nxt[i])) continue;
      const int j = w.nxt[i];
      auto on = [&](int k, const Line& l) {
        const auto ls = lines_of(w.el[k], m);
        return ls[0] == l || ls[1] == l;
      };
      const bool from_E = on(int(i), LE) && on(j, Le), from_e = on(int(i), Le) && on(j, LE);
      if (!from_E && !from_e) return false;
      if (p.ws.size() != 1) return false;
      std::vector<int> sil = corner_silhouette(c, p.ws[0], c.qt);
      std::erase(sil, p.e);
      if (sil.size() != 1) return false;
      const Line Lf{false, sil[0]};
      const BpElement a = *element_of(from_E ? LE : Le, Lf, m), b = *element_of(Lf, from_E ? Le : LE, m);
      if (w.find(a) >= 0 || w.find(b) >= 0) return false;
      const int ia = w.add(a), ib = w.add(b);
      w.link(int(i), ia), w.link(ia, ib), w.link(ib, j);
      *c.rule += "Sw+ ";
    }
    *c.rule += "S ";
    return true;
  }
  // The strip between E and e': visible now iff e' lies inside E (the blocked side faces the
  // inside, so the strip is inside the emitter and on e's open side).
  const bool strip_now = inward.dot(w0 - em.vertices[p.E]) > 0;
  auto on_strip_lines = [&](const BpElement& el) {
    const auto ls = lines_of(el, m);
    return ls[0] == LE || ls[1] == LE || ls[0] == Le || ls[1] == Le;
  };
  if (!strip_now) {  // the strip loops vanish
    int removed = 0;
    for (size_t s0 = 0; s0 < w.el.size(); ++s0) {
      if (!w.alive[s0]) continue;
      bool all = true;
      int j = int(s0);
      do {
        all = all && on_strip_lines(w.el[j]);
        j = w.nxt[j];
      } while (j != int(s0) && j >= 0);
      if (!all) continue;
      j = int(s0);
      do {
        w.kill(j);
        j = w.nxt[j];
      } while (j != int(s0));
      ++removed;
    }
    for (size_t i = 0; i < w.el.size(); ++i)
      if (w.alive[i] && renamed(w.el[i])) return false;  // a triple point left on a boundary
    *c.rule += removed ? "S- " : "S0 ";
    return true;
  }
  // The strip appears: nothing of it was visible (no triple point's element present).
  for (size_t i = 0; i < w.el.size(); ++i)
    if (w.alive[i] && renamed(w.el[i])) return false;
  if (!c.tracer) return false;
  // Stations along E at the new point: each cross line (x, or E_adj at an emitter vertex), with
  // its crossing on E and on e'; e's end vertices end the strip where no station bounds it.
  struct Station {
    double t;
    Line across;  // the line bounding the strip there, or E itself for an end of e
  };
  std::vector<Station> st;
  const Vec3 u = dE.normalized();
  for (int x : p.xs) {
    bool ok = true;
    const Vec3 q = c.eval.position(c.k, *element_of(LE, Line{false, x}, m), c.qt, &ok);
    if (!ok) return false;
    st.push_back({u.dot(q), Line{false, x}});
  }
  for (int v : p.vs) st.push_back({u.dot(em.vertices[v]), Line{true, v == p.E ? m.prev(p.E) : v}});
  for (const Vec3& x : {w0, w1}) st.push_back({u.dot(x), LE});
  std::sort(st.begin(), st.end(), [](const Station& a, const Station& b) { return a.t < b.t; });
  const DropAxisFrame fr(em.normal);
  std::vector<Vec2> outline;
  for (const Vec3& v : em.vertices) outline.push_back(fr.to2(v));
  int added = 0;
  for (size_t i = 0; i + 1 < st.size(); ++i) {
    const Station &a = st[i], &b = st[i + 1];
    if (!(b.t - a.t > c.tol)) continue;
    // The middle of the strip there: halfway between E's line and e'.
    const double tm = 0.5 * (a.t + b.t);
    const Vec3 onE = em.vertices[p.E] + (tm - u.dot(em.vertices[p.E])) * u;
    const Vec3 one = w0 + (tm - u.dot(w0)) * u;
    const Vec3 mid = 0.5 * (onE + one);
    const bool seen = point_in_polygon(outline, fr.to2(mid)) == PolygonSide::Inside &&
                      !c.tracer->occluded(c.qt, mid - c.qt, 1e-7, 1.0 - 1e-9);
    if (!seen) continue;
    if (a.across == LE || b.across == LE) return false;  // the strip runs past an end of e'
    const BpElement Ea = *element_of(LE, a.across, m), Eb = *element_of(LE, b.across, m);
    const BpElement ea = *element_of(Le, a.across, m), eb = *element_of(Le, b.across, m);
    // E runs with increasing t; the inside (where e' lies) is on its left, so E|a -> E|b -> e|b
    // -> e|a is counter-clockwise.
    const int i0 = w.add(Ea), i1 = w.add(Eb), i2 = w.add(eb), i3 = w.add(ea);
    w.link(i0, i1), w.link(i1, i2), w.link(i2, i3), w.link(i3, i0);
    ++added;
  }
  *c.rule += added ? "S+ " : "S0 ";
  return true;
}

// Both end vertices v1, v2 of a scene edge e parallel to a line L (an emitter edge, Fig. 8, or
// a scene edge, non-emitter EV) crossing L' at once: one mesh edge with the two generators. The
// single-vertex splices need e' x L, which is at infinity; taken together, the blocker's side
// e' enters a boundary piece of L as a notch (X -> L|f_a -> v_a -> v_b -> L|f_b -> W, f the
// other silhouette edge at each vertex, a the one nearer X) or withdraws from it (the reverse).
bool parallel_notch(const Ctx& c, Work& w, const Line& L, int v1, int v2) {
  const int nv = int(c.adj.vertex_edges.size());
  if (v1 < 0 || v2 < 0 || v1 >= nv || v2 >= nv) return false;
  int e = -1;
  for (EdgeId x : c.adj.vertex_edges[v1]) {
    const Edge& ed = c.scene.edges[x];
    if ((int(ed.v0) == v1 && int(ed.v1) == v2) || (int(ed.v0) == v2 && int(ed.v1) == v1)) e = x;
  }
  if (e < 0) return false;
  const Edge& ed = c.scene.edges[e];
  const Vec3 de = (c.scene.vertices[ed.v1] - c.scene.vertices[ed.v0]).normalized();
  if (L.emitter) {
    if (!edge_parallel_to(c, e, L.id)) return false;
  } else {
    if (L.id < 0 || L.id >= int(c.scene.edges.size())) return false;
    const Edge& le = c.scene.edges[L.id];
    if (!(de.cross((c.scene.vertices[le.v1] - c.scene.vertices[le.v0]).normalized()).norm() <= 1e-9)) return false;
  }
  const Emitter& m = *w.em;
  const Line Le{false, e};
  auto corner_at = [&](int v) {  // the element e|f of the lists at v, or -1
    for (size_t i = 0; i < w.el.size(); ++i) {
      if (!w.alive[i] || w.el[i].type != BpElement::Type::SceneEdgeSceneEdge) continue;
      const auto ls = lines_of(w.el[i], m);
      for (int s = 0; s < 2; ++s)
        if (ls[s] == Le && ls[1 - s].id >= 0 && ls[1 - s].id != e) {
          const Edge& f = c.scene.edges[ls[1 - s].id];
          if (int(f.v0) == v || int(f.v1) == v) return int(i);
        }
    }
    return -1;
  };
  const int a1 = corner_at(v1), a2 = corner_at(v2);
  if (a1 >= 0 && a2 >= 0) {  // withdrawing: L|f_a -> v_a -> v_b -> L|f_b, in either order
    for (auto [p, q] : {std::pair{a1, a2}, std::pair{a2, a1}}) {
      if (w.nxt[p] != q) continue;
      const int X = w.prv[p], Y = w.nxt[q];
      const auto ix = w.in_line(X), oy = w.out_line(Y);
      if (!ix || !oy || !(*ix == L) || !(*oy == L)) continue;
      const int XX = w.prv[X], YY = w.nxt[Y];
      if (XX == Y || YY == X) return false;
      w.kill(X), w.kill(p), w.kill(q), w.kill(Y);
      w.link(XX, YY);
      *c.rule += "N- ";
      return true;
    }
    return false;
  }
  if (a1 >= 0 || a2 >= 0) return false;
  // Entering: the other silhouette edge at each vertex, at the new point.
  int f[2];
  const int vv[2] = {v1, v2};
  for (int k = 0; k < 2; ++k) {
    const std::vector<int> sil = silhouette_at(c, vv[k], c.qt);
    if (sil.size() != 2 || std::find(sil.begin(), sil.end(), e) == sil.end()) return false;
    f[k] = sil[0] == e ? sil[1] : sil[0];
  }
  const auto c1 = element_of(L, Line{false, f[0]}, m), c2 = element_of(L, Line{false, f[1]}, m);
  if (!c1 || !c2 || w.find(*c1) >= 0 || w.find(*c2) >= 0) return false;
  Triple t{L, L, L, *c1, *c1, *c2, -1, -1, -1, line_direction(c, L, c.qt)};
  const Vec3 p1 = pos_new(c, *c1), p2 = pos_new(c, *c2);
  int X = -1;
  if (!find_piece(c, w, t, p1, p2, &X)) return false;
  const int W = w.nxt[X];
  const double tx = t.d3.dot(pos_new(c, w.el[X]));
  const bool first1 = std::abs(t.d3.dot(p1) - tx) < std::abs(t.d3.dot(p2) - tx);
  const int fa = first1 ? f[0] : f[1], fb = first1 ? f[1] : f[0];
  const int i0 = w.add(*element_of(L, Line{false, fa}, m)), i1 = w.add(BpElement::scene_edge_scene_edge(e, fa)),
            i2 = w.add(BpElement::scene_edge_scene_edge(e, fb)), i3 = w.add(*element_of(L, Line{false, fb}, m));
  w.link(X, i0), w.link(i0, i1), w.link(i1, i2), w.link(i2, i3), w.link(i3, W);
  *c.rule += "N+ ";
  return true;
}

// The scene edge at v parallel to scene line L (not L itself), or -1.
int edge_parallel_at(const Ctx& c, int v, const Line& L) {
  if (L.emitter || L.id < 0 || v < 0 || v >= int(c.adj.vertex_edges.size())) return -1;
  const Edge& le = c.scene.edges[L.id];
  const Vec3 dl = (c.scene.vertices[le.v1] - c.scene.vertices[le.v0]).normalized();
  for (EdgeId x : c.adj.vertex_edges[v]) {
    if (x == L.id) continue;
    const Edge& ed = c.scene.edges[x];
    if ((c.scene.vertices[ed.v1] - c.scene.vertices[ed.v0]).normalized().cross(dl).norm() <= 1e-9) return x;
  }
  return -1;
}

// One end vertex v of a scene edge e parallel to a scene line L crossing L' (non-emitter EV), the
// other end not (it lies on the lines that end the boundary piece: a book leaning on its
// neighbour): e' and L' are parallel, so the triple points of every line crossing both happen at
// once, and on a boundary piece of one of them that the other's projection spans, lying inside
// the region with its blocker towards the piece, the boundary switches line: each end's element
// renamed (a|L <-> a|e). Where the other's projection covers one end of the piece only, up to
// the projection v' of its end vertex v, the boundary steps ("Sl+"): along it from that end to
// v', back along v's other silhouette edge f (a chair's arm pad over its seat edge).
bool parallel_switch(const Ctx& c, Work& w, const Line& L, int e) {
  const Emitter& em = c.scene.emitters[c.k];
  const double e_off = em.normal.dot(em.vertices[0]);
  double size = 0;
  for (const Vec3& x : em.vertices) size = std::max(size, (x - em.vertices[0]).norm());
  auto project = [&](VertexId v, Vec3& out) {
    const Vec3 d = c.scene.vertices[v] - c.qt;
    const double dn = em.normal.dot(d);
    if (!(dn != 0)) return false;
    const double t = (e_off - em.normal.dot(c.qt)) / dn;
    if (!(t > 1)) return false;
    out = c.qt + t * d;
    return true;
  };
  const Line Le{false, e};
  int switched = 0;
  bool step = false;
  // The step withdrawing (the reverse of "Sl+" below): the boundary runs along e' to the
  // projection v' of an end vertex v of e, back along v's other silhouette edge f to L', and on
  // along L' (X -> x|e -> e|f -> f|L -> Y, or the mirror image); e' has crossed L' into L's
  // hidden side, so the corner at v' is hidden and L' bounds the region from x on: X -> x|L -> Y
  // (a drawer front's top edge over the desk's, beside its side edge). Kept only where L's
  // blocker hides all of e' and L's projection spans the new piece.
  for (size_t k = 0; k < w.el.size(); ++k) {
    if (!w.alive[k] || int(k) >= w.old_count || w.el[k].type != BpElement::Type::SceneEdgeSceneEdge) continue;
    const auto kl = lines_of(w.el[k], *w.em);
    const int s = kl[0] == Le ? 0 : kl[1] == Le ? 1 : -1;
    if (s < 0) continue;
    const int f = kl[1 - s].id;
    const Edge &ee = c.scene.edges[size_t(e)], &fe = c.scene.edges[size_t(f)];
    if (f == L.id || !(fe.v0 == ee.v0 || fe.v0 == ee.v1 || fe.v1 == ee.v0 || fe.v1 == ee.v1)) continue;
    const Line Lf{false, f};
    for (int dir = 0; dir < 2; ++dir) {
      // dir 0: P -> k -> F -> J with P on e' (its other line x), F = f|L; dir 1: the mirror
      // J -> F -> k -> P.
      const int F = dir ? w.prv[k] : w.nxt[k], P = dir ? w.nxt[k] : w.prv[k];
      if (F < 0 || P < 0 || F == P || !(w.el[F] == *element_of(Lf, L, em))) continue;
      const int J = dir ? w.prv[F] : w.nxt[F];
      const auto pe = dir ? w.shared(k, P) : w.shared(P, k), fl = dir ? w.shared(J, F) : w.shared(F, J);
      if (J == P || J == k || !pe || !(*pe == Le) || !fl || !(*fl == L)) continue;
      const auto x = dir ? w.out_line(P) : w.in_line(P);
      if (!x || *x == L || *x == Le) continue;
      const auto renamed = element_of(*x, L, em);
      if (!renamed || w.find(*renamed) >= 0) continue;
      // The new piece of L', from x|L to J (in boundary order), and e' beyond it: on L's hidden
      // side, both ends.
      const Vec3 pn = pos_new(c, *renamed), pj = pos_new(c, w.el[J]);
      const Vec3 a0 = dir ? pj : pn, a1 = dir ? pn : pj, d = a1 - a0;
      if (!(d.norm() > 1e-9 * size)) continue;
      const Edge& le = c.scene.edges[L.id];
      Vec3 b0, b1, l0, l1;
      if (!project(ee.v0, b0) || !project(ee.v1, b1) || !project(le.v0, l0) || !project(le.v1, l1)) continue;
      const Vec3 left = em.normal.cross(d).normalized();
      if (!(left.dot(b0 - a0) < -1e-9 * size && left.dot(b1 - a0) < -1e-9 * size)) continue;
      if (!(visible_side(c, L, c.qt, b0) < 0 && visible_side(c, L, c.qt, b1) < 0)) continue;
      const double t0 = d.dot(l0 - a0) / d.squaredNorm(), t1 = d.dot(l1 - a0) / d.squaredNorm();
      if (!(std::min(t0, t1) <= 1e-6 && std::max(t0, t1) >= 1 - 1e-6)) continue;
      w.el[size_t(P)] = *renamed;
      w.kill(int(k)), w.kill(F);
      if (dir)
        w.link(J, P);
      else
        w.link(P, J);
      *c.rule += "Sl- ";
      return true;
    }
  }
  for (size_t i = 0; i < w.el.size(); ++i) {
    if (!w.alive[i] || int(i) >= w.old_count) continue;
    const auto A = w.out_line(int(i));
    if (!A || !(*A == L || *A == Le)) continue;
    const Line B = *A == L ? Le : L;
    const int j = w.nxt[i];
    const auto ai = w.in_line(int(i)), aj = w.out_line(j);
    if (!ai || !aj) continue;
    const Vec3 pi = pos_new(c, w.el[i]), pj = pos_new(c, w.el[j]), d = pj - pi;
    if (!(d.norm() > 1e-9 * size)) continue;
    const Edge& be = c.scene.edges[B.id];
    Vec3 b0, b1;
    if (!project(be.v0, b0) || !project(be.v1, b1)) continue;
    const Vec3 left = em.normal.cross(d).normalized();
    if (!(left.dot(b0 - pi) > 1e-9 * size && left.dot(b1 - pi) > 1e-9 * size)) continue;  // B' inside
    const double t0 = d.dot(b0 - pi) / d.squaredNorm(), t1 = d.dot(b1 - pi) / d.squaredNorm();
    const double lo = std::min(t0, t1), hi = std::max(t0, t1);
    if (!(lo <= 1e-6 && hi >= 1 - 1e-6)) {
      // B' covers one end of the piece up to the projection v' of one of its end vertices: the
      // boundary runs along B' from that end to v', back to A' along the other silhouette edge f
      // at v, and on along A' (a step).
      const bool from_x = lo <= 1e-6 && hi > 1e-6 && hi < 1 - 1e-6, to_y = hi >= 1 - 1e-6 && lo > 1e-6 && lo < 1 - 1e-6;
      if (!from_x && !to_y) continue;
      const VertexId v = (from_x ? (t0 > t1) : (t0 < t1)) ? be.v0 : be.v1;
      const double tv = from_x ? hi : lo;
      const std::vector<int> sil = silhouette_at(c, int(v), c.qt);
      if (sil.size() != 2 || std::find(sil.begin(), sil.end(), B.id) == sil.end()) return false;
      const Line f{false, sil[0] == B.id ? sil[1] : sil[0]};
      if (!(visible_side(c, B, c.qt, pi + 0.5 * (from_x ? tv : 1 + tv) * d) < 0)) continue;
      const auto corner = element_of(B, f, em), foot = element_of(f, *A, em);
      const auto renamed = from_x ? element_of(*ai, B, em) : element_of(B, *aj, em);
      if (!corner || !foot || !renamed || w.find(*corner) >= 0 || w.find(*foot) >= 0 || w.find(*renamed) >= 0)
        return false;
      const int n1 = w.add(from_x ? *corner : *foot), n2 = w.add(from_x ? *foot : *corner);
      w.el[from_x ? i : size_t(j)] = *renamed;
      w.link(int(i), n1), w.link(n1, n2), w.link(n2, j);
      ++switched;
      step = true;
      continue;
    }
    if (!(visible_side(c, B, c.qt, 0.5 * (pi + pj)) < 0)) continue;  // B's blocker over the piece
    const auto ni = element_of(*ai, B, em), nj = element_of(B, *aj, em);
    if (!ni || !nj || w.find(*ni) >= 0 || w.find(*nj) >= 0) return false;
    w.el[i] = *ni, w.el[size_t(j)] = *nj;
    ++switched;
  }
  if (switched == 0) return false;
  *c.rule += step ? "Sl+ " : "Sl ";
  return true;
}

// Scene vertex v lies in the receiver's own plane, and that plane cuts the emitter: a polygon at
// v is parallel to the receiver, holds both points, and has emitter vertices strictly on both
// sides (events/receiver_horizon.h). Seen from there every edge of that plane projects onto one
// line, the horizon, which crosses the emitter.
bool vertex_on_receiver_horizon(const Ctx& c, int v) {
  if (!c.receiver_normal || v < 0 || v >= int(c.adj.vertex_polygons.size())) return false;
  const Emitter& em = c.scene.emitters[c.k];
  for (PolygonId p : c.adj.vertex_polygons[v]) {
    const Polygon& poly = c.scene.polygons[p];
    if (!(std::abs(poly.normal.dot(*c.receiver_normal)) > 1 - 1e-12) ||
        !(std::abs(poly.normal.dot(c.qf) - poly.offset) <= c.tol) ||
        !(std::abs(poly.normal.dot(c.qt) - poly.offset) <= c.tol))
      continue;
    bool above = false, below = false;
    for (const Vec3& x : em.vertices) {
      const double s = poly.normal.dot(x) - poly.offset;
      above |= s > c.tol, below |= s < -c.tol;
    }
    if (above && below) return true;
  }
  return false;
}

// An emitter edge E x vertex v event on the receiver's horizon (v in the receiver's plane, which
// cuts the emitter). The edges at v lying in that plane all project onto the horizon H, so at
// v' only an edge t at v leaving the plane can make a corner with H: the chord's end on E
// passing v' is the triple point (H, t', E), a flip with L1 = the in-plane line naming the chord
// and L2 = t. Without such a silhouette edge the event only renames the chord's end (its in-plane
// lines coincide from every point of the plane): the region, and its elements' positions, are the
// same on both sides, and the lists stay ("H").
// A scene edge lying in the receiver's plane (known from Ctx::receiver_normal): from every point
// of that plane it projects onto the horizon.
bool horizon_line(const Ctx& c, const Line& l) {
  if (!c.receiver_normal || l.emitter || l.id < 0 || l.id >= int(c.scene.edges.size())) return false;
  const Vec3& n = *c.receiver_normal;
  const double off = n.dot(c.qt);
  const Edge& ed = c.scene.edges[l.id];
  return std::abs(n.dot(c.scene.vertices[ed.v0]) - off) <= c.tol &&
         std::abs(n.dot(c.scene.vertices[ed.v1]) - off) <= c.tol;
}

// The lists in one form along the horizon of a receiver whose plane cuts the light. Seen from
// the plane all its edges are one line, so the explicit computation, deciding collinearity on
// the rounded point, may keep a vertex a|b between two of them, and names each end of a chord
// by the in-plane edge whose projection holds it — two different edges at the two ends. Neither
// is a triple point: the vertex is dropped (X -> a|b -> Y with Y on b becomes X -> Y with Y on
// a) and a chord's far end takes its near end's name, so consecutive elements share exactly one
// line again and the update rules find the names they look for. Positions do not change.
bool normalize_horizon(const Ctx& c, Work& w) {
  if (!c.receiver_normal) return false;
  const Emitter& m = *w.em;
  auto renamed = [&](int j, const Line& from, const Line& to) -> std::optional<BpElement> {
    const auto ls = lines_of(w.el[j], m);
    const Line& other = ls[0] == from ? ls[1] : ls[0];
    return element_of(to, other, m);
  };
  bool changed = false;
  for (bool again = true; again;) {
    again = false;
    for (size_t i = 0; i < w.el.size() && !again; ++i) {
      if (!w.alive[i]) continue;
      const auto ls = lines_of(w.el[i], m);
      const int X = w.prv[i], Y = w.nxt[i];
      if (horizon_line(c, ls[0]) && horizon_line(c, ls[1])) {
        const auto a = w.in_line(int(i)), b = w.out_line(int(i));
        if (!a || !b || w.loop_size(int(i)) <= 3) return changed;
        const auto e = renamed(Y, *b, *a);
        if (!e) return changed;
        const BpElement keep = w.el[Y];
        w.el[Y] = *e;
        w.link(X, Y);
        if (!w.shared(X, Y) || !w.shared(Y, w.nxt[Y])) {  // not a chord vertex after all
          w.el[Y] = keep;
          w.link(X, int(i)), w.link(int(i), Y);
          continue;
        }
        w.kill(int(i));
        again = changed = true;
        continue;
      }
      if (w.shared(int(i), Y)) continue;
      const auto ly = lines_of(w.el[Y], m);
      for (const Line& hi : ls)
        for (const Line& hy : ly)
          if (!again && !(hi == hy) && horizon_line(c, hi) && horizon_line(c, hy)) {
            const auto e = renamed(Y, hy, hi);
            if (!e) continue;
            const BpElement keep = w.el[Y];
            w.el[Y] = *e;
            if (!w.shared(int(i), Y) || !w.shared(Y, w.nxt[Y])) {
              w.el[Y] = keep;
              continue;
            }
            again = changed = true;
          }
    }
  }
  return changed;
}

// Scene vertex v projected through the new point onto the emitter's plane (false where the ray
// from the point through v does not reach that plane).
bool project_vertex(const Ctx& c, VertexId v, Vec3& out) {
  const Emitter& em = c.scene.emitters[c.k];
  const Vec3 d = c.scene.vertices[v] - c.qt;
  const double dn = em.normal.dot(d);
  if (!(dn != 0)) return false;
  const double s = (em.offset - em.normal.dot(c.qt)) / dn;
  if (!(s > 0) || !std::isfinite(s)) return false;
  out = c.qt + s * d;
  return true;
}

// A boundary piece along the horizon keeps a name that holds it. Seen from the plane every
// in-plane edge gives the same line, but a name carried over from another face may be an edge
// whose projection no longer holds the piece, and its line may run across the face: on it the
// plane through the point and the edge is undefined and Eq. 1 gets no position (a drawer
// handle's bottom edge, whose line crosses the drawer front). Such a piece is renamed after an
// in-plane edge whose projection covers it whole (both ends, so consecutive elements keep one
// line in common), as the explicit computation names it (explicit.cpp, label_loop: the smallest
// source holding the end; its sources are the polygons the point sees from behind, and every
// polygon of an open surface): the smallest such edge, else the smallest edge of any polygon
// not seen edge-on. Where none covers the piece, the name stays. Pieces starting at an element
// of index >= `fresh` (made by expand_horizon_strips, named by any in-plane edge) take that name
// even where theirs holds them.
bool name_horizon_pieces(const Ctx& c, Work& w, int fresh = -1) {
  if (!c.receiver_normal) return false;
  const Emitter& m = *w.em;
  const Vec3& n = *c.receiver_normal;
  // In-plane edges of polygons seen from the plane, with their rank: 0 a polygon seen from
  // behind or an open surface's boundary, 1 otherwise.
  std::optional<std::vector<std::pair<int, int>>> sources;
  auto in_plane_sources = [&]() -> const std::vector<std::pair<int, int>>& {
    if (!sources) {
      sources.emplace();
      for (int e = 0; e < int(c.scene.edges.size()); ++e) {
        if (!horizon_line(c, Line{false, e})) continue;
        const auto& ps = c.scene.edges[e].polygons;
        int rank = 2;
        for (PolygonId p : ps) {
          const Polygon& poly = c.scene.polygons[p];
          if (std::abs(poly.normal.dot(n)) > 1 - 1e-12) continue;  // seen edge-on
          rank = std::min(rank, ps.size() == 1 || poly.normal.dot(c.qt) - poly.offset < -c.tol ? 0 : 1);
        }
        if (rank < 2) sources->push_back({rank, e});
      }
      std::sort(sources->begin(), sources->end());
    }
    return *sources;
  };
  auto project = [&](VertexId v, Vec3& out) { return project_vertex(c, v, out); };
  // The projection of in-plane edge e covers the piece from p (parameter 0) to p + d (1).
  auto covers = [&](int e, const Vec3& p, const Vec3& d) {
    Vec3 a, b;
    const Edge& ed = c.scene.edges[e];
    if (!project(ed.v0, a) || !project(ed.v1, b)) return false;
    const double ta = d.dot(a - p) / d.squaredNorm(), tb = d.dot(b - p) / d.squaredNorm();
    return std::min(ta, tb) <= 1e-9 && std::max(ta, tb) >= 1 - 1e-9;
  };
  bool renamed = false;
  for (size_t i = 0; i < w.el.size(); ++i) {
    if (!w.alive[i]) continue;
    const auto L = w.out_line(int(i));
    if (!L || !horizon_line(c, *L)) continue;
    const int j = w.nxt[i];
    const auto A = w.in_line(int(i)), B = w.out_line(j);
    if (!A || !B || horizon_line(c, *A) || horizon_line(c, *B)) continue;
    const Vec3 pi = pos_new(c, w.el[i]), d = pos_new(c, w.el[size_t(j)]) - pi;
    if (!(d.squaredNorm() > 0) || (covers(L->id, pi, d) && !(fresh >= 0 && int(i) >= fresh))) continue;
    int best = -1;
    for (const auto& [rank, e] : in_plane_sources())
      if (covers(e, pi, d)) {
        best = e;
        break;
      }
    if (best < 0) continue;
    const auto ni = element_of(*A, Line{false, best}, m), nj = element_of(Line{false, best}, *B, m);
    if (!ni || !nj || w.find(*ni) >= 0 || w.find(*nj) >= 0) continue;
    w.el[i] = *ni, w.el[size_t(j)] = *nj;
    renamed = true;
  }
  if (renamed) *c.rule += "Hr ";
  return renamed;
}

bool horizon_vertex_event(const Ctx& c, Work& w, int v, const Line& L3) {
  const Vec3& n = *c.receiver_normal;
  auto in_plane = [&](int e) { return horizon_line(c, Line{false, e}); };
  const auto& at_v = c.adj.vertex_edges[v];
  auto incident = [&](const Line& l) {
    return !l.emitter && l.id >= 0 && std::find(at_v.begin(), at_v.end(), l.id) != at_v.end();
  };
  auto on_horizon = [&](const Line& l) { return horizon_line(c, l); };
  // The corner at v' in the lists: an edge at v leaving the plane, and the horizon (named by
  // any in-plane edge whose projection holds v') or another edge at v: Fig. 8 with its own lines.
  for (size_t i = 0; i < w.el.size(); ++i) {
    if (!w.alive[i]) continue;
    const auto ls = lines_of(w.el[i], *w.em);
    for (int s = 0; s < 2; ++s)
      if (incident(ls[s]) && !on_horizon(ls[s]) && (on_horizon(ls[1 - s]) || incident(ls[1 - s])))
        return flip(c, w, ls[1 - s], ls[s], L3);
  }
  // Edges at v leaving the plane that are silhouettes at the new point.
  std::vector<int> outs, ins;
  for (EdgeId e : at_v) {
    if (in_plane(e)) {
      for (PolygonId p : c.scene.edges[e].polygons)
        if (!(std::abs(c.scene.polygons[p].normal.dot(n)) > 1 - 1e-12)) {
          ins.push_back(e);  // an in-plane edge of a polygon seen from the plane: a source on H
          break;
        }
      continue;
    }
    const auto& ps = c.scene.edges[e].polygons;
    if (ps.size() == 1) {
      outs.push_back(e);
    } else if (ps.size() == 2) {
      const Polygon &a = c.scene.polygons[ps[0]], &b = c.scene.polygons[ps[1]];
      const double sa = a.normal.dot(c.qt) - a.offset, sb = b.normal.dot(c.qt) - b.offset;
      if ((sa > c.tol && sb < -c.tol) || (sa < -c.tol && sb > c.tol)) outs.push_back(e);
    }
  }
  if (outs.empty()) {
    *c.rule += "H ";
    return true;
  }
  if (outs.size() != 1 || ins.empty()) return false;
  // The chord's name: the in-plane line the lists pair with E (H meets E once), else the
  // smallest in-plane source at v.
  int h = *std::min_element(ins.begin(), ins.end());
  for (size_t i = 0; i < w.el.size(); ++i) {
    if (!w.alive[i]) continue;
    const auto ls = lines_of(w.el[i], *w.em);
    for (int s = 0; s < 2; ++s)
      if (ls[s] == L3 && on_horizon(ls[1 - s])) h = ls[1 - s].id;
  }
  return flip(c, w, Line{false, h}, Line{false, outs[0]}, L3);
}

// ---- Two lines parallel on the emitter plane, their strip closed by the horizon ----
// On a face of a closed solid whose plane cuts the emitter (a drawer front under a desk top),
// every ray from the face into the half-space behind its plane enters the solid: everything past
// the horizon H (the plane's trace on the emitter, events/receiver_horizon.h) is hidden, and the
// explicit lists bound the region there by H, named by an in-plane edge. Two lines parallel from
// the new point (a handle's edge perpendicular to the front, beside a light edge or another
// handle's edge: axis-aligned desks) meet at infinity, so a splice that needs their crossing
// (P1, P2', P4, P4' with L3 parallel to a corner line) names an element with no position. The
// strip between the two lines runs to H, so that element is the pair P|H -> H|Q, the walk up one
// line, along H and down the other; and the old lists' pair P|H -> H|Q of two parallel lines is
// that one crossing, for the splices to find (collapse_horizon_strips). Strips crossed by a
// third line before H are other triple points of the same event (the caller refuses crossings
// whose generators name both parallel lines again); shadow rays along each strip's middle
// check the result (parallel_strips_agree).

// q lies strictly inside the footprint of an object open at its bottom (cornell's blocks: five
// faces), of which e is a bottom edge: the cycle of the object's boundary edges (each in one
// polygon) from e lying in the plane of e and q. Nothing closes that footprint in the receiver's
// plane, but the object around it covers the emitter as a closed one would (the probes check it).
bool in_open_footprint(const Scene& scene, const SceneAdjacency& adj, EdgeId e, const Vec3& q, double tol) {
  const Edge& E = scene.edges[size_t(e)];
  if (E.polygons.size() != 1) return false;
  const Vec3 &a = scene.vertices[E.v0], &b = scene.vertices[E.v1];
  Vec3 n = (b - a).cross(q - a);
  if (!(n.norm() > 0)) return false;
  n.normalize();
  std::vector<VertexId> loop = {E.v0, E.v1};
  EdgeId prev = e;
  for (size_t steps = 0; steps < scene.edges.size(); ++steps) {
    const VertexId at = loop.back();
    EdgeId next = -1;
    for (EdgeId f : adj.vertex_edges[size_t(at)]) {
      const Edge& F = scene.edges[size_t(f)];
      if (f == prev || F.object != E.object || F.polygons.size() != 1) continue;
      const VertexId o = F.v0 == at ? F.v1 : F.v0;
      if (!(std::abs(n.dot(scene.vertices[o] - q)) <= tol)) continue;
      if (next >= 0) return false;  // not one simple cycle
      next = f;
    }
    if (next < 0) return false;
    const Edge& F = scene.edges[size_t(next)];
    const VertexId o = F.v0 == at ? F.v1 : F.v0;
    if (o == loop.front()) {
      // The cycle must be the object's whole boundary: a chimney (open at its top too) or a
      // wall with a window lets light in through its other boundary.
      size_t boundary = 0;
      for (PolygonId p : scene.objects[E.object].polygons)
        for (EdgeId f : scene.polygons[p].edges) boundary += scene.edges[size_t(f)].polygons.size() == 1;
      if (boundary != loop.size()) return false;
      const DropAxisFrame fr(n);
      std::vector<Vec2> poly;
      for (VertexId v : loop) poly.push_back(fr.to2(scene.vertices[v]));
      return point_in_polygon(poly, fr.to2(q)) == PolygonSide::Inside;
    }
    if (std::find(loop.begin(), loop.end(), o) != loop.end()) return false;
    loop.push_back(o);
    prev = next;
  }
  return false;
}

// The receiver polygon holding q in its plane, with normal n, when it is a face of a closed
// object (every edge of the object in two of its polygons) and its plane cuts the emitter: -1
// otherwise.
PolygonId closed_receiver_at(const Scene& scene, EmitterId k, const Vec3& q, const Vec3& n, double tol) {
  const Emitter& em = scene.emitters[k];
  bool above = false, below = false;
  for (const Vec3& v : em.vertices) {
    const double d = n.dot(v - q);
    above |= d > tol, below |= d < -tol;
  }
  if (!above || !below) return -1;
  for (size_t p = 0; p < scene.polygons.size(); ++p) {
    const Polygon& P = scene.polygons[p];
    if (!(std::abs(P.normal.dot(n)) > 1 - 1e-12) || !strictly_in_polygon(scene, PolygonId(p), q, tol)) continue;
    for (PolygonId o : scene.objects[P.object].polygons)
      for (EdgeId e : scene.polygons[o].edges)
        if (scene.edges[e].polygons.size() != 2) return -1;
    return PolygonId(p);
  }
  return -1;
}

// The name of H at the crossing of line P with it: a horizon line the lists already name, else
// the receiver's edge whose projection from the new point holds that crossing (the explicit
// computation's choice), else its first edge.
int horizon_name(const Ctx& c, const Work& w, const Line& P) {
  for (size_t i = 0; i < w.el.size(); ++i)
    if (w.alive[i])
      for (const Line& l : lines_of(w.el[i], *w.em))
        if (horizon_line(c, l)) return l.id;
  const Polygon& R = c.scene.polygons[size_t(c.closed_receiver)];
  bool ok = true;
  const Vec3 x = c.eval.position(c.k, *element_of(P, Line{false, R.edges[0]}, *w.em), c.qt, &ok);
  if (ok) {
    const Vec3 d = x - c.qt, &n = *c.receiver_normal;
    for (EdgeId e : R.edges) {
      const Vec3 &a = c.scene.vertices[c.scene.edges[e].v0], &b = c.scene.vertices[c.scene.edges[e].v1];
      const double sa = n.dot((a - c.qt).cross(d)), sb = n.dot((b - c.qt).cross(d));
      if (!((sa <= 0 && sb >= 0) || (sa >= 0 && sb <= 0)) || sa == sb) continue;
      if ((a + (sa / (sa - sb)) * (b - a) - c.qt).dot(d) > 0) return e;
    }
  }
  return R.edges[0];
}

// Two lines whose crossing has no position from the new point (parallel on the emitter plane).
bool parallel_at_new_point(const Ctx& c, const Line& p, const Line& q, const Emitter& m) {
  const auto e = element_of(p, q, m);
  if (!e) return false;
  bool ok = true;
  c.eval.position(c.k, *e, c.qt, &ok);
  return !ok;
}

// X -> P|H -> H|Q -> Y with P, Q parallel becomes X -> P|Q -> Y; the names of H are kept.
void collapse_horizon_strips(const Ctx& c, Work& w, std::vector<std::pair<BpElement, int>>& names) {
  for (bool changed = true; changed;) {
    changed = false;
    for (size_t i = 0; i < w.el.size() && !changed; ++i) {
      if (!w.alive[i]) continue;
      const int j = w.nxt[i];
      const auto h = w.shared(int(i), j), P = w.in_line(int(i)), Q = w.out_line(j);
      if (!h || !P || !Q || !horizon_line(c, *h) || horizon_line(c, *P) || horizon_line(c, *Q)) continue;
      if (w.prv[i] == j || !parallel_at_new_point(c, *P, *Q, *w.em)) continue;
      const BpElement pq = *element_of(*P, *Q, *w.em);
      const int X = w.prv[i], Y = w.nxt[j], a = w.add(pq);
      w.kill(int(i)), w.kill(j);
      w.link(X, a), w.link(a, Y);
      names.push_back({pq, h->id});
      changed = true;
    }
  }
}

// Every element with no position from the new point, entered along P and left along Q,
// becomes P|H -> H|Q (its strip noted for the shadow rays); then a crossing repeated at once is
// one, and a vertex between two pieces of H goes. False when an element has no position and is
// not such a corner.
bool expand_horizon_strips(const Ctx& c, Work& w, const std::vector<std::pair<BpElement, int>>& names) {
  bool any = false;
  const int first_new = int(w.el.size());
  for (size_t i = 0; i < w.el.size(); ++i) {
    if (!w.alive[i]) continue;
    bool ok = true;
    c.eval.position(c.k, w.el[i], c.qt, &ok);
    if (ok) continue;
    const auto P = w.in_line(int(i)), Q = w.out_line(int(i));
    if (!P || !Q || *P == *Q || horizon_line(c, *P) || horizon_line(c, *Q)) return false;
    int h = -1;
    for (const auto& [e, id] : names)
      if (e == w.el[i]) h = id;
    if (h < 0) h = horizon_name(c, w, *P);
    const Line H{false, h};
    const auto ph = element_of(*P, H, *w.em), hq = element_of(H, *Q, *w.em);
    if (!ph || !hq) return false;
    bool ok1 = true, ok2 = true;
    const Vec3 x1 = c.eval.position(c.k, *ph, c.qt, &ok1), x2 = c.eval.position(c.k, *hq, c.qt, &ok2);
    if (!ok1 || !ok2) return false;
    const int X = w.prv[i], Y = w.nxt[i], a = w.add(*ph), b = w.add(*hq);
    w.kill(int(i));
    w.link(X, a), w.link(a, b), w.link(b, Y);
    const Vec3 u = line_direction(c, *P, c.qt);
    if (u.norm() > 0) c.strips->push_back({0.5 * (x1 + x2), u.normalized(), x2 - x1});
    any = true;
  }
  if (!any) return true;
  for (bool changed = true; changed;) {
    changed = false;
    for (size_t i = 0; i < w.el.size() && !changed; ++i) {
      if (!w.alive[i]) continue;
      const int j = w.nxt[i], X = w.prv[i];
      if (j == int(i) || X == j) continue;
      if (w.join_repeat(int(i)) > 0) {
        changed = true;
        continue;
      }
      const auto a = w.in_line(int(i)), b = w.out_line(int(i));
      if (a && b && *a == *b && horizon_line(c, *a)) {
        w.kill(int(i));
        w.link(X, j);
        changed = true;
      }
    }
  }
  *c.rule += "|H ";
  name_horizon_pieces(c, w, first_new);
  return true;
}

// Loops of `r` made wholly by this crossing (none of their elements in the old lists: a corner
// triangle or a strip appearing) are hidden nowhere by a polygon other than those of their own
// lines: a thin strip between two parallel edges' projections is below the spacing of
// boundary_seen's rays, and where a third blocker hides its middle, the corner triangles it was
// built from do not know. A convex loop is tested exactly (each candidate blocker projected
// through q onto the emitter plane and clipped to the loop); other loops by a ray to their
// vertices' centroid.
bool new_loops_seen(const Ctx& c, const FaceBackprojection& old, const FaceBackprojection& r) {
  if (!c.tracer) return true;
  const Emitter& em = c.scene.emitters[c.k];
  for (int k = 0; k < r.loops(); ++k) {
    const int b = r.loop_begin(k), e = r.loop_end[k];
    bool fresh = true;
    for (int i = b; i < e && fresh; ++i)
      fresh = std::find(old.elements.begin(), old.elements.end(), r.elements[i]) == old.elements.end();
    if (!fresh) continue;
    std::vector<Vec3> pts;
    std::vector<Line> ls;
    for (int i = b; i < e; ++i) {
      pts.push_back(c.eval.position(c.k, r.elements[i], c.qt));
      for (const Line& l : lines_of(r.elements[i], em))
        if (std::find(ls.begin(), ls.end(), l) == ls.end()) ls.push_back(l);
    }
    const size_t n = pts.size();
    bool convex = true;
    for (size_t i = 0; i < n && convex; ++i)
      convex = em.normal.dot((pts[i] - pts[(i + n - 1) % n]).cross(pts[(i + 1) % n] - pts[i])) > 0;
    if (!convex) {
      Vec3 g = Vec3::Zero();
      for (const Vec3& x : pts) g += x;
      if (!seen_past_lines(c, g / double(n), ls)) return false;
      continue;
    }
    std::vector<PolygonId> cand;
    c.tracer->polygons_in_pyramid(c.qt, pts, cand);
    double size = 0;
    for (const Vec3& x : pts) size = std::max(size, (x - pts[0]).norm());
    for (PolygonId pid : cand) {
      const Polygon& p = c.scene.polygons[pid];
      bool own = std::abs(p.normal.dot(c.qt) - p.offset) <= c.tol;  // the receiver
      for (const Line& L : ls)
        if (!L.emitter && L.id >= 0)
          for (PolygonId q : c.scene.edges[L.id].polygons) own = own || q == pid;
      if (own) continue;
      const std::vector<Vec3> proj = hidden_part(c, pid, pts);
      double area = 0;
      for (size_t j = 1; j + 1 < proj.size(); ++j)
        area += em.normal.dot((proj[j] - proj[0]).cross(proj[j + 1] - proj[0]));
      if (std::abs(area) > 1e-9 * size * size) return false;
    }
  }
  return true;
}

// Scene edges a and b meet at scene vertex v: v is an end of one and an end of, or rests on,
// the other (a T-contact).
bool edges_meet_at(const Ctx& c, int a, int b, int v) {
  if (a < 0 || b < 0 || v < 0) return false;
  auto end_of = [&](int e) { return int(c.scene.edges[e].v0) == v || int(c.scene.edges[e].v1) == v; };
  auto on = [&](int e) {
    const auto under = resting_on(c, v);
    return end_of(e) || std::find(under.begin(), under.end(), e) != under.end();
  };
  return (end_of(a) && on(b)) || (end_of(b) && on(a));
}

// A surface of three lines two of which meet at a scene vertex v is not a quadric: it is the
// plane of v and the third line, the EV surface of v (Fig. 8 for E_eEE (E, e1, e2) with e1, e2
// meeting at v; Fig. 9a for EEE). Where that EV surface generates the same mesh edge, the
// three-line generator is the same triple point again (the corner at v', corner_silhouette)
// and is left out.
bool repeats_an_ev_generator(const Ctx& c, const Generator& x, const std::vector<Generator>& g) {
  if (x.type != SurfaceType::EeEE && x.type != SurfaceType::EEE) return false;
  for (const Generator& y : g) {
    if (x.type == SurfaceType::EeEE && y.type == SurfaceType::EmitterEdgeVertex && y.ids[0] == x.ids[0] &&
        edges_meet_at(c, x.ids[1], x.ids[2], y.ids[1]))
      return true;
    if (x.type == SurfaceType::EEE && y.type == SurfaceType::NonEmitterEV && y.ids[2] < 0)
      for (int r = 0; r < 3; ++r)
        if (x.ids[r] == y.ids[1] && edges_meet_at(c, x.ids[(r + 1) % 3], x.ids[(r + 2) % 3], y.ids[0])) return true;
  }
  return false;
}

// A non-emitter EV surface (v, e) and an E_eEE surface (E, e, a) with a ending at v on one mesh
// edge: a' passes through v', so the E_eEE triple point e' x a' is v' itself, and it lies on E:
// the Fig. 8 event (E, v) and the EV event (v, e) at one point, E, e' and every silhouette edge
// at v concurrent. That is no triple point, and no order of the two flips is the explicit lists'
// (a larger light's edge meeting a chair's or desk's corner just as it crosses another edge's
// projection: the corner's notch and the piece cut off by E were lost); the crossing is refused.
bool ev_corner_on_emitter_edge(const Ctx& c, const std::vector<Generator>& g) {
  for (const Generator& x : g) {
    if (x.type != SurfaceType::EeEE) continue;
    for (const Generator& y : g) {
      if (y.type != SurfaceType::NonEmitterEV || y.ids[2] >= 0 || y.ids[0] < 0) continue;
      for (int r = 1; r <= 2; ++r) {
        const int a = x.ids[3 - r];
        if (x.ids[r] == y.ids[1] && a >= 0 &&
            (int(c.scene.edges[a].v0) == y.ids[0] || int(c.scene.edges[a].v1) == y.ids[0]))
          return true;
      }
    }
  }
  return false;
}

// An EEE surface {e1, e2, x} of two coplanar scene edges is the plane of e1 and e2 (the lines
// through the point where x pierces it, eee_surfaces.h / nonemitter_ev.h), and the non-emitter EV
// surface (v, e1) of an end v of e2 (or (v, e2), v an end of e1) is that plane too: seen from a
// point of it, e1' and e2' coincide, and crossing it is one event whatever lines reach it (the
// line switch and notch of parallel edges, parallel_switch / parallel_notch). Where both
// generate one mesh edge, the EEE generator repeats the plane crossing and is left out.
bool coplanar_pair_plane(const Ctx& c, const Generator& x) {
  if (x.type != SurfaceType::EEE || x.ids[0] < 0 || x.ids[1] < 0) return false;
  const Edge &p = c.scene.edges[x.ids[0]], &q = c.scene.edges[x.ids[1]];
  const Vec3 &a = c.scene.vertices[p.v0], d1 = c.scene.vertices[p.v1] - a, d2 = c.scene.vertices[q.v0] - a,
             d3 = c.scene.vertices[q.v1] - a;
  return std::abs(d1.cross(d2).dot(d3)) <= 1e-9 * d1.norm() * d2.norm() * d3.norm();
}

bool repeats_a_coplanar_ev_plane(const Ctx& c, const Generator& x, const std::vector<Generator>& g) {
  if (!coplanar_pair_plane(c, x)) return false;
  auto end_of = [&](int e, int v) { return int(c.scene.edges[e].v0) == v || int(c.scene.edges[e].v1) == v; };
  for (const Generator& y : g) {
    if (y.type != SurfaceType::NonEmitterEV || y.ids[2] >= 0 || y.ids[0] < 0) continue;
    for (int r = 0; r < 2; ++r)
      if (x.ids[r] == y.ids[1] && end_of(x.ids[1 - r], y.ids[0])) return true;
  }
  return false;
}

// The event's triple point lies behind a closed receiver's plane (collapse_horizon_strips): its
// scene vertex v, or its emitter vertex, strictly behind it, so the ray from the point through it
// stays behind the plane, where everything is hidden. No boundary of the lists is there, and
// the lists stay ("Hb").
bool behind_closed_receiver(const Ctx& c, const Vec3& x) {
  if (c.closed_receiver < 0 || !(c.receiver_normal->dot(x - c.qt) < -c.tol)) return false;
  *c.rule += "Hb ";
  return true;
}

// ---- Collinear chains: one line named by several edges ----
// A subdivided face's side is a chain of collinear edges joined at straight vertices; from every
// point they project onto one line. The explicit computation names each end of a boundary piece
// along it by the chain's edge whose projection holds that end and runs on along the piece (the
// smallest such: explicit.cpp, label_loop), so the two ends of one piece may name two edges
// that share no id (a chair seat's side split at its middle: E3|e536 -> E2|e542). Before the
// splices every such piece takes one name (join_collinear_names): the chain's edge a generator
// names (the line the event moves), else its first end's; after them each end is named as the
// explicit computation names it (name_collinear_ends). Positions depend on the line alone.

// The scene edges the generators name as lines, then the edges at their scene vertices (the
// corner there is named by the chain's edge ending at the vertex).
std::vector<int> generator_lines(const Ctx& c, const std::vector<Generator>& g) {
  std::vector<int> out;
  for (const Generator& x : g) switch (x.type) {
      case SurfaceType::EmitterVertexEdge:
      case SurfaceType::NonEmitterEV:
        out.push_back(x.ids[1]);
        break;
      case SurfaceType::EeEE:
        out.push_back(x.ids[1]), out.push_back(x.ids[2]);
        break;
      case SurfaceType::EEE:
        out.push_back(x.ids[0]), out.push_back(x.ids[1]), out.push_back(x.ids[2]);
        break;
      default:
        break;
    }
  for (const Generator& x : g) {
    const int v = x.type == SurfaceType::EmitterEdgeVertex ? x.ids[1]
                  : x.type == SurfaceType::NonEmitterEV    ? x.ids[0]
                                                           : -1;
    if (v >= 0 && v < int(c.adj.vertex_edges.size()))
      for (EdgeId e : c.adj.vertex_edges[size_t(v)]) out.push_back(e);
  }
  return out;
}

bool join_collinear_names(const Ctx& c, Work& w, const std::vector<int>& named) {
  const Emitter& m = *w.em;
  bool changed = false;
  for (size_t i = 0; i < w.el.size(); ++i) {
    if (!w.alive[i]) continue;
    const int j = w.nxt[i];
    if (j == int(i)) continue;
    const int ki = piece_component(c, w, int(i), j), kj = piece_component(c, w, j, int(i));
    if (ki < 0 || kj < 0 || piece_component(c, w, int(i), w.prv[i]) == ki || piece_component(c, w, j, w.nxt[j]) == kj)
      continue;
    const Line a = lines_of(w.el[i], m)[size_t(ki)], b = lines_of(w.el[size_t(j)], m)[size_t(kj)];
    if (a.emitter || a.id < 0 || (*c.chain)[size_t(a.id)] < 0) continue;
    int n = -1;
    for (int e : named)
      if (one_line(c, a, Line{false, e})) {
        n = e;
        break;
      }
    if (n < 0) n = a.id;
    if (a.id == n && b.id == n) continue;
    const auto ni = with_line(w.el[i], ki, Line{false, n}, m), nj = with_line(w.el[size_t(j)], kj, Line{false, n}, m);
    if (!ni || !nj) continue;
    const int fi = w.find(*ni), fj = w.find(*nj);
    if ((fi >= 0 && fi != int(i)) || (fj >= 0 && fj != j)) continue;
    w.el[i] = *ni, w.el[size_t(j)] = *nj;
    changed = true;
  }
  return changed;
}

void name_collinear_ends(const Ctx& c, Work& w) {
  const Emitter& em = c.scene.emitters[c.k];
  double size = 0;
  for (const Vec3& v : em.vertices) size = std::max(size, (v - em.vertices[0]).norm());
  auto project = [&](VertexId v, Vec3& out) { return project_vertex(c, v, out); };
  std::vector<std::pair<int, BpElement>> sub;
  for (size_t i = 0; i < w.el.size(); ++i) {
    if (!w.alive[i]) continue;
    const auto ls = lines_of(w.el[i], em);
    auto nl = ls;
    const int kp = piece_component(c, w, int(i), w.prv[i]), kn = piece_component(c, w, int(i), w.nxt[i]);
    if (kp < 0 || kn < 0 || kp == kn) continue;
    for (const auto& [k, nb] : {std::pair{kp, w.prv[i]}, std::pair{kn, w.nxt[i]}}) {
      const Line& L = ls[size_t(k)];
      if (L.emitter || L.id < 0 || (*c.chain)[size_t(L.id)] < 0) continue;
      const Vec3 d = line_direction(c, L, c.qt);
      if (!(d.norm() > 0)) continue;
      const Vec3 u = d.normalized();
      const double ti = u.dot(pos_new(c, w.el[i])), tn = u.dot(pos_new(c, w.el[size_t(nb)]));
      const double eps = 1e-9 * (size + std::abs(ti));
      for (int e : (*c.chain_members)[size_t((*c.chain)[size_t(L.id)])]) {
        Vec3 a, b;
        const Edge& ed = c.scene.edges[size_t(e)];
        if (!project(ed.v0, a) || !project(ed.v1, b)) continue;
        const double lo = std::min(u.dot(a), u.dot(b)), hi = std::max(u.dot(a), u.dot(b));
        if (lo <= ti + eps && ti - eps <= hi && (tn > ti ? hi > ti + eps : lo < ti - eps)) {
          nl[size_t(k)] = Line{false, e};
          break;
        }
      }
    }
    if (nl == ls) continue;
    if (const auto e = element_of(nl[0], nl[1], em)) sub.push_back({int(i), *e});
  }
  for (const auto& [i, e] : sub) w.el[size_t(i)] = e;
}

// Scene vertex v is a straight vertex of a collinear chain from both points: its silhouette
// edges there are two edges of one chain, and it rests on nothing. Its projection is no corner
// of any outline, so a line sweeping over it changes the region nowhere, only which of the two
// edges names the pieces there (name_collinear_ends): the lists stay ("C").
bool straight_vertex(const Ctx& c, int v) {
  if (v < 0 || !resting_on(c, v).empty()) return false;
  for (const Vec3* q : {&c.qf, &c.qt}) {
    const std::vector<int> sil = silhouette_at(c, v, *q);
    if (sil.size() != 2 || !same_chain(c, Line{false, sil[0]}, Line{false, sil[1]})) return false;
  }
  *c.rule += "C ";
  return true;
}

// The plane of two coplanar scene edges e1, e2 (an EEE generator {e1, e2, x}, x piercing it)
// crossed from empty lists. Seen from the plane e1' and e2' coincide; off it, the region between
// them is where a point of the emitter plane lies on different sides of the planes through q and
// each edge (both oriented by the edges' plane), two convex sectors. Only that region changes,
// so from nothing seen the new region lies in it; where the scene's polygons cover both sectors
// (region_covered) the lists stay empty ("Pe"). Else no rule: the strip's opening is not derived.
bool coplanar_plane_from_empty(const Ctx& c, const Work& w, const Generator& g) {
  for (size_t i = 0; i < w.el.size(); ++i)
    if (w.alive[i]) return false;
  const Emitter& em = c.scene.emitters[c.k];
  if (!convex_emitter(em)) return false;
  const Edge &p = c.scene.edges[size_t(g.ids[0])], &q = c.scene.edges[size_t(g.ids[1])];
  const Vec3 &a = c.scene.vertices[p.v0], &b = c.scene.vertices[p.v1];
  Vec3 np = (b - a).cross(c.scene.vertices[q.v0] - a);
  if (!(np.norm() > 0)) np = (b - a).cross(c.scene.vertices[q.v1] - a);
  if (!(np.norm() > 0)) return false;
  auto plane_normal = [&](const Edge& e) {  // of the plane through q and e, oriented by np
    const Vec3 n = (c.scene.vertices[e.v0] - c.qt).cross(c.scene.vertices[e.v1] - c.qt);
    return n.dot(np) < 0 ? Vec3(-n) : n;
  };
  const Vec3 n1 = plane_normal(p), n2 = plane_normal(q);
  if (!(n1.norm() > 0) || !(n2.norm() > 0)) return false;
  for (const double s : {1.0, -1.0}) {
    std::vector<Vec3> sector(em.vertices.begin(), em.vertices.end());
    clip_to_halfspace(sector, s * n1, c.qt);
    if (!sector.empty()) clip_to_halfspace(sector, -s * n2, c.qt);
    if (!region_covered(c, sector)) return false;
  }
  *c.rule += "Pe ";
  return true;
}

bool apply_generator(const Ctx& c, Work& w, const Generator& g) {
  const Emitter& m = *w.em;
  switch (g.type) {
    case SurfaceType::EmitterVertexEdge: {  // Fig. 7
      const int s = g.ids[0];
      if (behind_closed_receiver(c, m.vertices[size_t(s)])) return true;
      return flip(c, w, Line{true, m.prev(s)}, Line{true, s}, Line{false, g.ids[1]});
    }
    case SurfaceType::EmitterEdgeVertex: {  // Fig. 8
      // An emitter edge x vertex event on the receiver's horizon (v in the receiver's plane): the
      // chord's end on E passes v', where the in-plane edges naming the horizon there change;
      // those lines all coincide with the horizon from every point of the plane, so the region,
      // and its elements' positions, are the same on both sides: the lists stay.
      if (vertex_on_receiver_horizon(c, g.ids[1])) return horizon_vertex_event(c, w, g.ids[1], Line{true, g.ids[0]});
      if (behind_closed_receiver(c, c.scene.vertices[size_t(g.ids[1])])) return true;
      if (straight_vertex(c, g.ids[1])) return true;
      const Line L3{true, g.ids[0]};
      Line L1, L2;
      return vertex_corner(c, w, g.ids[1], L3, L1, L2) && flip(c, w, L1, L2, L3);
    }
    case SurfaceType::NonEmitterEV: {                              // Fig. 9(a)
      if (g.ids[2] >= 0) return cross_face_plane(c, w, g.ids[2]);  // a face seen edge-on
      const Line L3{false, g.ids[1]};
      // v on the receiver's horizon: as for Fig. 8 there, with the scene line sweeping over v'
      // (the in-plane edges at v are one line, the horizon, from every point of the plane).
      if (vertex_on_receiver_horizon(c, g.ids[0])) {
        *c.rule += "Hv ";
        return horizon_vertex_event(c, w, g.ids[0], L3);
      }
      if (behind_closed_receiver(c, c.scene.vertices[size_t(g.ids[0])])) return true;
      if (straight_vertex(c, g.ids[0])) return true;
      Line L1, L2;
      return vertex_corner(c, w, g.ids[0], L3, L1, L2) && flip(c, w, L1, L2, L3);
    }
    case SurfaceType::EeEE:  // Fig. 9(b)
      return flip(c, w, Line{false, g.ids[1]}, Line{false, g.ids[2]}, Line{true, g.ids[0]});
    case SurfaceType::EEE: {  // Fig. 9(c): no line is distinguished; try each as the sweeper
      // Two coplanar lines (the plane of a parallel pair): no triangle collapses, the strip between
      // them opens or closes at once; no splice here (the lists come from the explicit computation).
      if (coplanar_pair_plane(c, g)) return coplanar_plane_from_empty(c, w, g);
      for (int r = 0; r < 3; ++r) {
        Work t = w;
        if (flip(c, t, Line{false, g.ids[(r + 1) % 3]}, Line{false, g.ids[(r + 2) % 3]}, Line{false, g.ids[r]})) {
          w = std::move(t);
          return true;
        }
      }
      return false;
    }
    default:
      return false;
  }
}

}  // namespace

std::string IncrementalUpdater::check(const FaceBackprojection& bp, const Vec3& q) const {
  const Emitter& em = scene_.emitters[bp.emitter];
  const Emitter& m = em;
  double size = 0;
  for (const Vec3& v : em.vertices) size = std::max(size, (v - em.vertices[0]).norm());
  const double eps = 1e-9 * size;
  BpScratch s;
  eval_.positions(bp, q, s);
  const Vec3 u = (em.vertices[1] - em.vertices[0]).normalized(), v = em.normal.cross(u);
  auto p2 = [&](int i) { return Vec2(s.pos[i].dot(u), s.pos[i].dot(v)); };
  for (size_t i = 0; i < bp.elements.size(); ++i)
    for (size_t j = i + 1; j < bp.elements.size(); ++j)
      if (bp.elements[i] == bp.elements[j]) return "repeated element";
  double total = 0;
  for (int k = 0; k < bp.loops(); ++k) {
    const int b = bp.loop_begin(k), e = bp.loop_end[k];
    if (e - b < 3) return "loop with fewer than 3 elements";
    for (int i = b; i < e; ++i) {
      const int j = i + 1 < e ? i + 1 : b;
      const auto a = lines_of(bp.elements[i], m), c = lines_of(bp.elements[j], m);
      // (Two edges of one collinear chain are one line: name_collinear_ends.)
      auto one = [&](const Line& x, const Line& y) {
        return x == y || (!x.emitter && !y.emitter && x.id >= 0 && y.id >= 0 && chain_[size_t(x.id)] >= 0 &&
                          chain_[size_t(x.id)] == chain_[size_t(y.id)]);
      };
      int n = 0;
      for (const Line& x : a)
        for (const Line& y : c) n += one(x, y);
      if (n != 1) return "consecutive elements share no line";
      bool defined = true;
      eval_.position(bp.emitter, bp.elements[i], q, &defined);
      if (!defined || !s.pos[i].allFinite()) return "undefined position";
      // A scene line through an emitter vertex (a blocker touching the light there) meets both
      // emitter edges at that vertex: an update may then leave a zero-length edge, which the
      // explicit computation never has.
      if ((s.pos[i] - s.pos[j]).norm() <= eps) return "zero-length edge";
      if (bp.elements[i].type == BpElement::Type::EmitterEdgeSceneEdge) {
        const Vec3 v0 = em.vertices[bp.elements[i].a], d = em.vertices[size_t(em.next(bp.elements[i].a))] - v0;
        const double t = d.dot(s.pos[i] - v0) / d.squaredNorm();
        if (t < -1e-9 || t > 1 + 1e-9) return "type 2 element off its emitter edge";
      }
    }
    const double a = eval_.loop_area(bp.emitter, bp, k, s);
    if (std::abs(a) <= eps * eps) return "degenerate loop";
    total += a;
  }
  if (total < -eps * size || total > em.area + eps * size) return "area outside [0, emitter area]";
  // No two edges cross properly.
  struct Seg {
    Vec2 a, b;
    int i, j;
  };
  std::vector<Seg> segs;
  for (int k = 0; k < bp.loops(); ++k) {
    const int b = bp.loop_begin(k), e = bp.loop_end[k];
    for (int i = b; i < e; ++i) {
      const int j = i + 1 < e ? i + 1 : b;
      segs.push_back({p2(i), p2(j), i, j});
    }
  }
  auto orient = [](const Vec2& a, const Vec2& b, const Vec2& c) {
    return (b.x() - a.x()) * (c.y() - a.y()) - (b.y() - a.y()) * (c.x() - a.x());
  };
  const double tol = 1e-9 * size * size;
  for (size_t x = 0; x < segs.size(); ++x)
    for (size_t y = x + 1; y < segs.size(); ++y) {
      const Seg &A = segs[x], &B = segs[y];
      if (A.i == B.i || A.i == B.j || A.j == B.i || A.j == B.j) continue;
      const double o1 = orient(A.a, A.b, B.a), o2 = orient(A.a, A.b, B.b);
      const double o3 = orient(B.a, B.b, A.a), o4 = orient(B.a, B.b, A.b);
      if (((o1 > tol && o2 < -tol) || (o1 < -tol && o2 > tol)) && ((o3 > tol && o4 < -tol) || (o3 < -tol && o4 > tol)))
        return "edges cross";
    }
  return "";
}

// The footprint test of the D0 rule (a closed cycle of an open object's bottom edges, or a polygon
// of the object lying in the receiver's plane).
bool IncrementalUpdater::in_footprint(const Generator& d0, const Vec3& q) const {
  if (d0.type != SurfaceType::D0Contact || d0.ids[0] < 0) return false;
  if (in_open_footprint(scene_, adj_, d0.ids[0], q, tol_)) return true;
  for (PolygonId p : scene_.edges[size_t(d0.ids[0])].polygons)
    if (in_resting_polygon(p, q)) return true;
  return false;
}

IncrementalUpdater::Result IncrementalUpdater::cross(const FaceBackprojection& from, const GeneratorList& gens,
                                                     const Vec3& q_from, const Vec3& q_to, FaceBackprojection& out,
                                                     std::string* rule, const Vec3* receiver_normal) const {
  std::vector<Generator> g;
  std::vector<PolygonId> patches;  // faces seen edge-on, by coplanar patch
  bool d0 = false;
  for (const Generator& x : gens) {
    if (x.type == SurfaceType::PolygonBoundary) continue;
    if (x.type == SurfaceType::D0Contact) {
      d0 = true;
      // Into the footprint of an object resting on the receiver (q_to inside its polygon that
      // lies in the receiver's plane): that polygon is seen edge-on and the object around
      // covers the whole emitter, so nothing is seen (the probes check it: an open object lets
      // light in). Out of it, or along a touching edge, the lists are not derived from the
      // other side.
      if (x.ids[0] >= 0) {
        if (in_footprint(x, q_to)) {
          out = empty_lists(from.emitter);
          if (rule) *rule = "D0 ";
          return Result::Ok;
        }
      }
      continue;
    }
    // The generators of one face seen edge-on (one per extreme vertex) are one crossing.
    if (x.type == SurfaceType::NonEmitterEV && x.ids[2] >= 0) {
      Outline o;
      if (coplanar_outline(scene_, x.ids[2], tol_, o)) {
        if (std::find(patches.begin(), patches.end(), o.root) != patches.end()) continue;
        patches.push_back(o.root);
      }
    }
    g.push_back(x);
  }
  if (d0) return Result::D0;
  if (g.empty()) return Result::NoRule;
  const Emitter& m = scene_.emitters[from.emitter];
  std::string names;
  std::vector<PolygonId> absent;
  std::vector<Strip> strips;
  const Ctx c{scene_,       adj_,   eval_,   from.emitter, q_from,  q_to,      receiver_normal, tol_,
              contact_tol_, &names, tracer_, &absent,      &strips, &resting_, &chain_,         &chain_members_};
  {
    const std::vector<Generator> all = g;
    std::erase_if(g, [&](const Generator& x) {
      return repeats_an_ev_generator(c, x, all) || repeats_a_coplanar_ev_plane(c, x, all);
    });
  }
  if (ev_corner_on_emitter_edge(c, g)) return Result::Multi;
  FaceBackprojection base = from;
  std::string prefix;
  Work w0 = Work::of(from, m);
  const bool on_horizon = normalize_horizon(c, w0), at_contact = normalize_resting(c, w0);
  const bool collinear = join_collinear_names(c, w0, generator_lines(c, g));
  if (on_horizon || at_contact || collinear) {
    base = FaceBackprojection();
    base.emitter = from.emitter;
    if (!w0.extract(base)) return Result::Check;
    prefix = std::string(on_horizon ? "Hn " : "") + (at_contact ? "Tn " : "") + (collinear ? "Cn " : "");
  }
  // A scene edge parallel to an emitter edge: all the edge's triple points at once.
  // (Where its splices do not apply, the triple points are tried one at a time below.)
  // The lists of `w` become the answer when they check at q_to (the splice rules below).
  auto accept = [&](Work& w) {
    name_horizon_pieces(c, w);
    name_collinear_ends(c, w);
    FaceBackprojection r;
    r.emitter = from.emitter;
    if (!w.extract(r) || !check(r, q_to).empty()) return false;
    out = std::move(r);
    if (rule) *rule = prefix + names;
    return true;
  };
  if (ParallelGroup pg; parallel_group(c, g, pg)) {
    Work w = Work::of(base, m);
    if (cross_parallel(c, w, pg)) {
      merge_opposite_pieces(c, w);
      if (accept(w)) return Result::Ok;
      // The one event's splice applied, with an emitter vertex on E and an end vertex of e among
      // its triple points, and its lists fail the check (a piece shorter than check() allows).
      // Where e is parallel to E up to rounding only (a rotated scene), the flips one at a time
      // below took the pair's crossing for a corner and put the edge's projection in place of
      // the light edge's piece it runs beside (P1 then P1' or P4' then P4: a rotated desk's
      // handle edge, its end crossing the light edge as the light's vertex reaches the edge's
      // projection); the crossing is refused there. Where e is exactly parallel to E
      // (axis-aligned scenes) those flips give the explicit lists on every crossing of the
      // builtin scenes, and are kept.
      if (!pg.vs.empty() && !pg.ws.empty() && !parallel_exactly(c, pg.e, pg.E)) return Result::Check;
    }
    names.clear();
  }
  // End vertices of edges parallel to the scene line L they cross (non-emitter EV, all with one
  // L): both ends of one edge give a notch, one end a line switch.
  if (!g.empty() && std::all_of(g.begin(), g.end(), [&](const Generator& x) {
        return x.type == SurfaceType::NonEmitterEV && x.ids[2] < 0 && x.ids[1] == g[0].ids[1] &&
               edge_parallel_at(c, x.ids[0], Line{false, g[0].ids[1]}) >= 0;
      })) {
    const Line L{false, g[0].ids[1]};
    std::vector<std::pair<int, std::vector<int>>> by_edge;  // parallel edge -> its vertices among the generators
    for (const Generator& x : g) {
      const int e = edge_parallel_at(c, x.ids[0], L);
      auto it = std::find_if(by_edge.begin(), by_edge.end(), [&](const auto& p) { return p.first == e; });
      if (it == by_edge.end())
        by_edge.push_back({e, {x.ids[0]}});
      else
        it->second.push_back(x.ids[0]);
    }
    Work w = Work::of(base, m);
    bool ok = true;
    for (const auto& [e, vs] : by_edge)
      ok = ok &&
           (vs.size() == 2 ? parallel_notch(c, w, L, vs[0], vs[1]) : vs.size() == 1 && parallel_switch(c, w, L, e));
    if (ok) {
      merge_opposite_pieces(c, w);
      if (accept(w)) return Result::Ok;
    }
    names.clear();
  }
  // The two end vertices of an edge parallel to the line they cross.
  if (g.size() == 2 && g[0].type == g[1].type &&
      ((g[0].type == SurfaceType::EmitterEdgeVertex && g[0].ids[0] == g[1].ids[0]) ||
       (g[0].type == SurfaceType::NonEmitterEV && g[0].ids[2] < 0 && g[1].ids[2] < 0 && g[0].ids[1] == g[1].ids[1]))) {
    const bool fig8 = g[0].type == SurfaceType::EmitterEdgeVertex;
    const Line L = fig8 ? Line{true, g[0].ids[0]} : Line{false, g[0].ids[1]};
    const int v1 = fig8 ? g[0].ids[1] : g[0].ids[0], v2 = fig8 ? g[1].ids[1] : g[1].ids[0];
    Work w = Work::of(base, m);
    if (parallel_notch(c, w, L, v1, v2) && accept(w)) return Result::Ok;
    names.clear();
  }
  if (g.size() > 3) return Result::Multi;
  std::sort(g.begin(), g.end());
  bool any_rule = false;
  // Several coincident surfaces on one edge: their flips are at distinct triple points (or the
  // edge is degenerate); try the orders and keep the first whose result checks, preferring one
  // where every flip acts: "P0" (a corner triangle that would appear is not seen) is decided on
  // the lists as they stand, so where two triple points meet (a blocker corner reaching an
  // emitter edge just as another edge's projection does) the order that updates the other first
  // is the one that sees it.
  std::optional<FaceBackprojection> best;
  std::string best_names;
  int best_p0 = std::numeric_limits<int>::max();
  auto count_p0 = [](const std::string& n) {
    int k = 0;
    for (size_t at = n.find("P0 "); at != std::string::npos; at = n.find("P0 ", at + 1)) ++k;
    return k;
  };
  // `horizon`: the crossings of parallel lines as pairs on the horizon of a closed receiver
  // (expand_horizon_strips), tried only where the splices fail without them.
  auto try_orders = [&](const Ctx& cx, bool horizon) {
    do {
      Work w = Work::of(base, m);
      names.clear();
      absent.clear();
      strips.clear();
      std::vector<std::pair<BpElement, int>> horizon_names;
      if (horizon) collapse_horizon_strips(cx, w, horizon_names);
      bool ok = true;
      for (const Generator& x : g) ok = ok && apply_generator(cx, w, x);
      if (!ok) continue;
      any_rule = true;
      if (horizon && !expand_horizon_strips(cx, w, horizon_names)) continue;
      merge_opposite_pieces(cx, w);
      name_horizon_pieces(cx, w);
      name_collinear_ends(cx, w);
      FaceBackprojection r;
      r.emitter = from.emitter;
      if (!w.extract(r)) continue;
      if (const std::string why = check(r, q_to); !why.empty()) {
        if (rule) *rule = prefix + names + "(check: " + why + ")";
        continue;
      }
      if (std::any_of(absent.begin(), absent.end(), [&](PolygonId f) { return projection_overlaps(cx, f, r); }))
        continue;
      if (!parallel_strips_agree(cx, r)) {
        if (rule) *rule = prefix + names + "(strip seen)";
        continue;
      }
      if (!new_loops_seen(cx, base, r)) {
        if (rule) *rule = prefix + names + "(new loop not seen)";
        continue;
      }
      const int p0 = count_p0(names);
      if (p0 < best_p0) best = std::move(r), best_names = names, best_p0 = p0;
      if (p0 == 0) break;
    } while (std::next_permutation(g.begin(), g.end()));
  };
  try_orders(c, false);
  // Where two lines of a generator are parallel from the new point, every triple point along
  // their strip is one event, which the strip rule does not derive.
  auto names_a_parallel_pair = [&](const Generator& x) {
    if (x.type == SurfaceType::EEE)
      return parallel_at_new_point(c, Line{false, x.ids[0]}, Line{false, x.ids[1]}, m) ||
             parallel_at_new_point(c, Line{false, x.ids[0]}, Line{false, x.ids[2]}, m) ||
             parallel_at_new_point(c, Line{false, x.ids[1]}, Line{false, x.ids[2]}, m);
    if (x.type == SurfaceType::EeEE)
      return parallel_at_new_point(c, Line{true, x.ids[0]}, Line{false, x.ids[1]}, m) ||
             parallel_at_new_point(c, Line{true, x.ids[0]}, Line{false, x.ids[2]}, m) ||
             parallel_at_new_point(c, Line{false, x.ids[1]}, Line{false, x.ids[2]}, m);
    // (A face seen edge-on is no triple point: its walk is not a splice of crossings.)
    return x.type == SurfaceType::NonEmitterEV && x.ids[2] >= 0;
  };
  if (!best && receiver_normal && c.tracer && std::none_of(gens.begin(), gens.end(), names_a_parallel_pair)) {
    Ctx ch = c;
    ch.closed_receiver = closed_receiver_at(scene_, from.emitter, q_to, *receiver_normal, tol_);
    if (ch.closed_receiver >= 0) try_orders(ch, true);
  }
  if (best) {
    out = std::move(*best);
    if (rule) *rule = prefix + best_names;
    return Result::Ok;
  }
  if (!any_rule) return g.size() > 1 ? Result::Multi : Result::NoRule;
  return Result::Check;
}

// Shadow rays on both sides of every edge of `bp` at q: a point just inside the region next to
// the edge's midpoint must see the emitter there, a point just outside must not (hidden, or off
// the emitter). Where a crossing's lists lost or invented a piece (an event that the edge's
// generators do not name), some edge is off its true place and one of its two rays disagrees.
bool IncrementalUpdater::boundary_seen(const FaceBackprojection& bp, const Vec3& q, const Vec3& origin, BpScratch& s,
                                       const FaceBackprojection* old) const {
  if (!tracer_) return true;
  // An edge x -> y of `bp` that the old lists do not have (made by the crossing).
  auto is_new_edge = [&](const BpElement& x, const BpElement& y) {
    for (int k = 0; k < old->loops(); ++k)
      for (int i = old->loop_begin(k); i < old->loop_end[k]; ++i) {
        const int j = i + 1 < old->loop_end[k] ? i + 1 : old->loop_begin(k);
        if (old->elements[size_t(i)] == x && old->elements[size_t(j)] == y) return false;
      }
    return true;
  };
  const Emitter& em = scene_.emitters[bp.emitter];
  double size = 0;
  for (const Vec3& v : em.vertices) size = std::max(size, (v - em.vertices[0]).norm());
  const DropAxisFrame fr(em.normal);
  std::vector<std::vector<Vec2>> outline(size_t(em.loops()));  // the emitter's loops (holes too)
  for (size_t k = 0; k < em.vertices.size(); ++k) outline[size_t(em.loop_of(int(k)))].push_back(fr.to2(em.vertices[k]));
  const Vec3 up = origin - q;  // the receiving side
  const Vec3 un = up.normalized();
  // Points behind the receiver's horizon decide nothing (the lists are not clipped by it: Eq. 1 is).
  auto above = [&](const Vec3& p) { return up.dot(p - origin) > 0; };
  auto seen = [&](const Vec3& p) {
    return point_in_loops(outline, fr.to2(p)) == PolygonSide::Inside &&
           !tracer_->occluded(origin, p - origin, 0.0, 1.0 - 1e-9);
  };
  // A ray that disagrees with the lists is decided again in double precision against every
  // polygon near it (segment_clear): next to a short edge or between two nearly coincident edges'
  // projections, single-precision tracing cannot tell which side of an edge it passes. From q
  // itself, whose lists these are (the receiver's plane holds it: not crossed), not from the
  // lifted origin, which sees the region shifted by more than a short edge's probes are off it.
  auto seen_exactly = [&](const Vec3& p) {
    if (point_in_loops(outline, fr.to2(p)) != PolygonSide::Inside) return false;
    return segment_clear(scene_, *tracer_, q, p, tol_, [](PolygonId) { return false; });
  };
  eval_.positions(bp, q, s);
  std::vector<std::vector<Vec2>> loops;
  for (int k = 0; k < bp.loops(); ++k) {
    loops.emplace_back();
    for (int i = bp.loop_begin(k); i < bp.loop_end[k]; ++i) loops.back().push_back(fr.to2(s.pos[i]));
  }
  // Distance from p (2-D) to the claimed boundary, leaving out edge `skip` of loop `skip_loop`.
  auto boundary_distance = [&](const Vec2& p2, int skip_loop, int skip) {
    double best = std::numeric_limits<double>::infinity();
    for (size_t k = 0; k < loops.size(); ++k)
      for (size_t i = 0; i < loops[k].size(); ++i) {
        if (int(k) == skip_loop && int(i) == skip) continue;
        const Vec2 &a = loops[k][i], &b = loops[k][(i + 1) % loops[k].size()], d = b - a;
        const double t = std::clamp((p2 - a).dot(d) / std::max(d.squaredNorm(), 1e-300), 0.0, 1.0);
        best = std::min(best, (p2 - (a + t * d)).norm());
      }
    return best;
  };
  for (int k = 0; k < bp.loops(); ++k) {
    const int b = bp.loop_begin(k), e = bp.loop_end[k];
    for (int i = b; i < e; ++i) {
      const Vec3 &a = s.pos[i], &c = s.pos[i + 1 < e ? i + 1 : b];
      const Vec3 d = c - a;
      const double len = d.norm();
      if (!(len > 1e-9 * size)) continue;
      const Vec3 left = em.normal.cross(d) / len;  // the region lies to the left of a -> c
      const Vec3 mid = a + 0.5 * d;
      // Off the edge by less than the region's width there (2-D distances in the drop-axis frame
      // scale with the 3-D ones by a bounded factor; a quarter leaves room for it).
      const double off = std::min({1e-3 * size, 0.25 * len, 0.25 * boundary_distance(fr.to2(mid), k, i - b)});
      // Nearer the edge than single-precision tracing resolves (the tracer's point error there:
      // a short edge next to the emitter's, a thin sliver, a corner triangle 2e-5 of the light
      // wide), the rays are decided in double precision alone; nearer than that resolves, an
      // edge of the old lists is taken as it was, and an edge this crossing made is not known.
      const bool exact_only = !(off > std::max(1e-6 * size, tracer_->point_error(mid).norm()));
      if (exact_only && !(off > 1e-8 * size)) {
        if (old && is_new_edge(bp.elements[size_t(i)], bp.elements[size_t(i + 1 < e ? i + 1 : b)])) return false;
        continue;
      }
      auto lit = [&](const Vec3& p) { return exact_only ? seen_exactly(p) : seen(p); };
      const Vec3 inside = mid + off * left, outside = mid - off * left;
      // An edge along the receiver's own horizon (its plane cutting the light): the one of its two
      // points that lies behind the horizon decides nothing (as for the probes below); the other
      // still must agree with the lists. On the plane: relative to the distance from q.
      if (std::abs(un.dot(a - q)) <= 1e-9 * (a - q).norm() && std::abs(un.dot(c - q)) <= 1e-9 * (c - q).norm()) {
        if ((above(inside) && !lit(inside)) || (above(outside) && lit(outside))) return false;
        continue;
      }
      if (exact_only ? !seen_exactly(inside) || seen_exactly(outside)
                     : (!seen(inside) && !seen_exactly(inside)) || (seen(outside) && seen_exactly(outside)))
        return false;
    }
  }
  // Points spread over the emitter: seen exactly where the lists claim them (none for empty
  // lists, all for the whole emitter), except on the claimed boundary.
  for (const Vec3& p : probes_[bp.emitter]) {
    if (!above(p)) continue;
    const Vec2 p2 = fr.to2(p);
    // Rays closer to the claimed boundary than single-precision tracing resolves decide nothing.
    if (boundary_distance(p2, -1, -1) < 1e-4 * size) continue;
    const PolygonSide side = loops.empty() ? PolygonSide::Outside : point_in_loops(loops, p2);
    if (side == PolygonSide::Boundary) continue;
    if ((side == PolygonSide::Inside) != seen(p) && (side == PolygonSide::Inside) != seen_exactly(p)) return false;
  }
  return true;
}

// ---- drivers ----------------------------------------------------------------------------

MeshBackprojections backproject_faces(DiscontinuityMesh& dm, const RayTracer& tracer, BpMethod method, int threads,
                                      BackprojectionStats* stats) {
  const auto t0 = std::chrono::steady_clock::now();
  MeshBackprojections out;
  out.method = method;
  BackprojectionStats st;
  st.method = to_string(method);
  if (method == BpMethod::None) {
    if (stats) *stats = st;
    return out;
  }
  const Scene& scene = dm.scene();
  const ExplicitBackprojector explicit_bp(scene, tracer);
  const SceneAdjacency adj(scene);
  const IncrementalUpdater updater(scene, adj, &tracer);
  const auto& recs = dm.receivers();
  const double scale = std::max(1e-300, scene.bounds().extent());
  std::vector<std::vector<FaceBackprojection>> lists(recs.size());
  std::vector<BackprojectionStats> per(recs.size());
  auto run_receiver = [&](size_t ri) {
    const ReceiverRecord& rec = recs[ri];
    const ReceiverMesh& m = *rec.mesh;
    const Emitter& em = scene.emitters[rec.emitter];
    BackprojectionStats& s = per[ri];
    const int n = m.num_faces();
    auto& L = lists[ri];
    L.assign(n, FaceBackprojection());
    std::vector<Vec3> q(n);
    for (int f = 1; f < n; ++f) q[f] = m.frame().to_3d(m.interior_point(FaceHandle(f)));
    // From scratch: the explicit computation, unless one blocker certifies the face sees nothing
    // (umbra_certificate.h: its lists are then exactly the explicit ones, empty).
    auto explicit_face = [&](int f) {
      if (method == BpMethod::Incremental && umbra_by_one_blocker(scene, tracer, rec.emitter, q[f], 1e-9 * scale)) {
        ++s.umbra_certified;
        L[f] = empty_lists(rec.emitter);
        return;
      }
      ++s.explicit_faces;
      L[f] = lists_of(explicit_bp.compute(rec.emitter, q[f]));
    };
    s.faces += n - 1;
    if (method == BpMethod::Explicit) {
      for (int f = 1; f < n; ++f) explicit_face(f);
      return;
    }
    const FaceBackprojection full = full_lists(rec.emitter, em);
    // Every crossing's result is checked with shadow rays (IncrementalUpdater::boundary_seen):
    // where an event is missing from the mesh, or the edge's generators do not name all that
    // changes there (coincident events of an axis-aligned scene), an update would carry the
    // error on; a rejected crossing leaves the face to another neighbour or to the explicit
    // computation (a fallback).
    std::vector<char> done(n, 0);
    std::deque<int> queue;
    BpScratch scratch;
    // Neighbours across edges other than the emitter plane's trace: no update rule crosses it
    // (on its far side the emitter is seen from behind).
    auto crossable = [&](HalfedgeHandle h) {
      for (const Generator& g : m.generators(m.edge(h)))
        if (g.type == SurfaceType::EmitterPlane) return false;
      return true;
    };
    // f lies in the footprint of an object resting on the receiver along one of its D0 lines.
    auto in_a_footprint = [&](int f) {
      for (HalfedgeHandle h : m.boundary_halfedges(FaceHandle(f)))
        for (const Generator& x : m.generators(m.edge(h)))
          if (updater.in_footprint(x, q[f])) return true;
      return false;
    };
    auto push_neighbours = [&](int f) {
      for (HalfedgeHandle h : m.boundary_halfedges(FaceHandle(f))) {
        const int g = m.neighbour(h).i;
        if (g > 0 && !done[g] && crossable(h)) queue.push_back(g);
      }
    };
    // Faces behind the emitter's plane see nothing of it (exactly what the explicit computation
    // returns there).
    for (int f = 1; f < n; ++f)
      if (!(em.normal.dot(q[f] - em.vertices[0]) > 0)) {
        L[f] = empty_lists(rec.emitter);
        done[f] = 1;
        ++s.seeded;
      }
    std::vector<IncrementalUpdater::Result> last(n, IncrementalUpdater::Result::NoRule);
    // A refused crossing is refused again when its face comes back to the queue (a known face's
    // lists never change): each is tried once, its reason kept for the fallback statistics.
    std::vector<signed char> refused(size_t(m.num_halfedges()), -1);
    for (;;) {
      while (!queue.empty()) {
        const int f = queue.front();
        queue.pop_front();
        if (done[f]) continue;
        for (HalfedgeHandle h : m.boundary_halfedges(FaceHandle(f))) {
          const int g = m.neighbour(h).i;
          if (g <= 0 || !done[g] || !crossable(h)) continue;
          if (refused[size_t(h.i)] >= 0) {
            last[f] = IncrementalUpdater::Result(refused[size_t(h.i)]);
            continue;
          }
          const GeneratorList& gens = m.generators(m.edge(h));
          auto r = updater.cross(L[g], gens, q[g], q[f], L[f], nullptr, &rec.normal);
          if (r == IncrementalUpdater::Result::Ok &&
              !updater.boundary_seen(L[f], q[f], q[f] + 1e-7 * scale * rec.normal, scratch, &L[g])) {
            r = IncrementalUpdater::Result::Check;
            ++s.probe_rejections;
          }
          last[f] = r;
          if (r != IncrementalUpdater::Result::Ok) refused[size_t(h.i)] = static_cast<signed char>(r);
          if (r == IncrementalUpdater::Result::Ok) {
            done[f] = 1;
            ++s.crossings;
            int ng = 0;
            for (const Generator& x : gens) ng += x.type != SurfaceType::PolygonBoundary;
            if (ng > 1) ++s.multi_generator;
            break;
          }
        }
        if (done[f]) push_neighbours(f);
      }
      // Every face reachable by updates is done; compute one more explicitly, preferring a
      // face next to a known one (a fallback) over a fresh start (one per receiver, or per
      // part of it beyond the emitter plane's trace). A fresh start is taken outside the
      // footprints of objects resting on the receiver where there is such a face: from a
      // footprint's empty lists no update derives the faces beyond its D0 lines, while from
      // outside the D0 rule derives the footprint.
      int pick = -1;
      bool adjacent = false, pick_in_footprint = false;
      for (int f = 1; f < n && !adjacent; ++f) {
        if (done[f]) continue;
        bool nb = false;
        for (HalfedgeHandle h : m.boundary_halfedges(FaceHandle(f))) {
          const int g = m.neighbour(h).i;
          if (g > 0 && done[g] && crossable(h)) nb = true;
        }
        if (nb) {
          pick = f, adjacent = true;
        } else if (pick < 0 || pick_in_footprint) {
          const bool in = in_a_footprint(f);
          if (pick < 0 || !in) pick = f, pick_in_footprint = in;
        }
      }
      if (pick < 0) break;
      explicit_face(pick);
      done[pick] = 1;
      if (adjacent) {
        ++s.fallbacks;
        switch (last[pick]) {
          case IncrementalUpdater::Result::D0:
            ++s.fallback_d0;
            break;
          case IncrementalUpdater::Result::Check:
            ++s.fallback_check;
            break;
          case IncrementalUpdater::Result::Multi:
            ++s.fallback_multi;
            break;
          default:
            ++s.fallback_no_rule;
            break;
        }
      } else {
        ++s.explicit_starts;
      }
      push_neighbours(pick);
    }
  };

  // Largest receivers first: one large mesh started last would set the wall time alone. Each
  // receiver's lists depend on it alone, so the order changes only the schedule.
  std::vector<size_t> order(recs.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::stable_sort(order.begin(), order.end(),
                   [&](size_t a, size_t b) { return recs[a].mesh->num_faces() > recs[b].mesh->num_faces(); });
  tbb::task_arena arena(threads > 0 ? threads : tbb::task_arena::automatic);
  arena.execute([&] {
    tbb::parallel_for(
        tbb::blocked_range<size_t>(0, order.size(), 1),
        [&](const tbb::blocked_range<size_t>& r) {
          for (size_t i = r.begin(); i < r.end(); ++i) run_receiver(order[i]);
        },
        tbb::simple_partitioner());
  });
  // Intern serially, in receiver order (deterministic indices).
  for (size_t ri = 0; ri < recs.size(); ++ri) {
    ReceiverMesh& m = *recs[ri].mesh;
    for (int f = 1; f < m.num_faces(); ++f)
      m.set_backprojection(FaceHandle(f), out.store.intern(std::move(lists[ri][f])));
    const BackprojectionStats& s = per[ri];
    st.faces += s.faces, st.explicit_faces += s.explicit_faces, st.crossings += s.crossings;
    st.multi_generator += s.multi_generator, st.seeded += s.seeded, st.explicit_starts += s.explicit_starts;
    st.fallbacks += s.fallbacks, st.fallback_d0 += s.fallback_d0, st.fallback_no_rule += s.fallback_no_rule;
    st.fallback_check += s.fallback_check, st.fallback_multi += s.fallback_multi;
    st.probe_rejections += s.probe_rejections, st.umbra_certified += s.umbra_certified;
  }
  st.distinct = out.store.size();
  st.stored_elements = out.store.stored_elements();
  st.time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  if (stats) *stats = st;
  return out;
}

}  // namespace penumbra

#include "events/nonemitter_ev.h"

#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>

namespace penumbra {
namespace {

constexpr double kTol = 1e-9;  // on unit-vector dot products, as the emitter EV wedges

struct Scratch {
  std::vector<uint32_t> stamp;
  uint32_t query = 0;
  std::vector<PolygonId> polygons, more;
  std::vector<EdgeId> edges;
  std::vector<PolygonId> faces_done;  // face planes at the current vertex already given a wedge
};

class Finder {
 public:
  Finder(const Scene& scene, const SceneAdjacency& adj, const VoxelGrid* grid, EmitterId k,
         const std::vector<char>* resting)
      : scene_(scene), adj_(adj), grid_(grid), em_(scene.emitters[k]), k_(k), resting_(resting) {
    scale_ = std::max(1e-300, scene.bounds().extent());
    front_eps_ = 1e-9 * scale_;
    centroid_ = Vec3::Zero();
    for (const Vec3& s : em_.vertices) centroid_ += s;
    centroid_ /= double(em_.vertices.size());
    const int m = int(em_.vertices.size());
    convex_ = em_.hole_begin.empty();
    for (int i = 0; i < m; ++i) {
      const Vec3 &a = em_.vertices[i], &b = em_.vertices[em_.next(i)], &c = em_.vertices[em_.next(em_.next(i))];
      if ((b - a).cross(c - b).dot(em_.normal) < 0) convex_ = false;
    }
  }

  // The wedges of vertex v, appended to `out`; returns the edges examined.
  long vertex(VertexId v, Scratch& s, std::vector<Wedge>& out) const {
    const Vec3 pv = scene_.vertices[v];
    const double hv = height(pv);
    candidates(pv, hv, s);
    s.edges.clear();
    if (embedded(v, pv, s.polygons)) return 0;
    for (PolygonId p : s.polygons) {
      if (!in_pyramid(scene_.polygons[p], pv, hv)) continue;
      for (EdgeId e : scene_.polygons[p].edges)
        if (scene_.edges[e].v0 != v && scene_.edges[e].v1 != v) s.edges.push_back(e);
    }
    std::sort(s.edges.begin(), s.edges.end());
    s.edges.erase(std::unique(s.edges.begin(), s.edges.end()), s.edges.end());
    s.faces_done.clear();
    for (EdgeId e : s.edges) pair(v, pv, hv, e, s, out);
    return long(s.edges.size());
  }

  // The rest of a face seen edge-on: seen from a point P of its plane, every edge of face f
  // projects onto the one line where the plane cuts the emitter's, so where the visible region's
  // boundary runs along that line it passes from one edge of f to another as P crosses the
  // plane (the box's front face: its top edge bounds the shadow in front of it, its bottom edge
  // behind). The per-vertex wedges above hold the rays through f's corners; the rays through
  // its interior are covered by the fans from the two ends of each chord interval through f's
  // edges (the fan of an inner chord point lies between those and the corners' rays), and where
  // other polygons crossing the plane hide some of those rays, by the fans from the chord
  // through the ends of their cuts (occluder_fans).
  void face_fill(PolygonId f, Scratch& s, std::vector<Wedge>& out) const {
    const Polygon& p = scene_.polygons[f];
    bool in_front = false;
    for (VertexId q : p.vertices) in_front |= height(scene_.vertices[q]) > front_eps_;
    if (!in_front) return;
    const auto xs = chord(p.normal, p.offset);
    for (size_t c = 0; c + 1 < xs.size(); c += 2) {
      if (!(xs[c + 1].first > xs[c].first)) continue;
      for (const Vec3& q : {xs[c].second, xs[c + 1].second})
        for (EdgeId e : p.edges) {
          Vec3 a = scene_.vertices[scene_.edges[e].v0], b = scene_.vertices[scene_.edges[e].v1];
          const double ha = height(a), hb = height(b);
          if (ha <= front_eps_ && hb <= front_eps_) continue;
          if (ha < front_eps_) a = a + (b - a) * ((front_eps_ - ha) / (hb - ha));
          if (hb < front_eps_) b = b + (a - b) * ((front_eps_ - hb) / (ha - hb));
          // q on e's line: the fan through e is a single ray.
          if ((a - q).cross(b - q).norm() <= 1e-12 * (a - q).norm() * (b - q).norm()) continue;
          Wedge w;
          w.generator.type = SurfaceType::NonEmitterEV;
          w.generator.emitter = k_;
          w.generator.ids = {-1, e, f};
          w.from_point = true;
          w.gen_a = w.gen_b = q;
          w.blk_a = a, w.blk_b = b;
          w.normal = p.normal, w.offset = p.offset;
          w.emitter_side = 0;
          out.push_back(w);
        }
      occluder_fans(f, xs[c].second, xs[c + 1].second, s, out);
    }
  }

  // The chord of the emitter cut by plane n.x = offset: the crossings of the emitter's outline
  // (vertices on the plane count as on its positive side: each crossing once, as in the casting's
  // plane cut) with their positions u along the plane's line in the emitter plane, sorted by u
  // (pairs of them bound the chord's intervals); none when the plane misses the emitter. Sorted
  // by the crossings' own positions: a crossing edge's start vertex may lie anywhere along the
  // line (two of a sheared light's tie, and the chord was dropped).
  std::vector<std::pair<double, Vec3>> chord(const Vec3& n, double offset) const {
    const int m = int(em_.vertices.size());
    std::vector<double> ds(m);
    bool pos = false, neg = false;
    for (int i = 0; i < m; ++i) {
      ds[i] = n.dot(em_.vertices[i]) - offset;
      if (std::abs(ds[i]) <= kTol * scale_) ds[i] = 0;
      pos |= ds[i] >= 0, neg |= ds[i] < 0;
    }
    std::vector<std::pair<double, Vec3>> xs;
    if (!pos || !neg) return xs;
    const Vec3 dl = n.cross(em_.normal);
    for (int i = 0; i < m; ++i) {
      const int j = em_.next(i);
      if ((ds[i] >= 0) == (ds[j] >= 0)) continue;
      const Vec3 &a = em_.vertices[i], &b = em_.vertices[j];
      const Vec3 x = ds[i] == 0 ? a : (ds[j] == 0 ? b : Vec3(a + (b - a) * (ds[i] / (ds[i] - ds[j]))));
      xs.push_back({dl.dot(x), x});
    }
    std::sort(xs.begin(), xs.end(), [](const auto& x, const auto& y) { return x.first < y.first; });
    return xs;
  }

  // The plane of two coplanar scene edges e1, e2 of different polygons (parallel, or with
  // crossing lines: a monitor's base edge and its screen's bottom edge) cutting the emitter: seen
  // from a point P of the plane both project onto one line, so a strip between e1' and e2' opens
  // or closes as P crosses it (the fans of eeee_coplanar_wedges from the chord's ends). Where an
  // edge x pierces the plane at o (the monitor's neck, a lamp's head), that strip ends at x': the
  // lines e1', e2' and x' are concurrent for every P of the plane on a ray from the chord through
  // o that meets both edges — the EEE surface {e1, e2, x}, whose quadric degenerates into the
  // plane — and those rays bound the event on the receivers beyond, as the window fans of a face
  // seen edge-on (occluder_fans). Each fan takes the chord points whose line through o meets both
  // edges and supports x's object (split where it passes an end of either edge, their lines'
  // crossing, or the plane of a polygon at x), in the emitter-edge x vertex form (origins on the
  // chord, through o), seen beyond the farther edge.
  void pair_fans(EdgeId e1, EdgeId e2, const Vec3& n, double d, Scratch& s, std::vector<Wedge>& out) const {
    // e1' and e2' bound the strip only as silhouettes: the plane supports both objects there.
    if (!plane_supports_edge(scene_, e1, n, d, kTol) || !plane_supports_edge(scene_, e2, n, d, kTol)) return;
    const auto xs = chord(n, d);
    if (xs.size() < 2) return;
    const Vec3 &a1 = scene_.vertices[scene_.edges[e1].v0], &b1 = scene_.vertices[scene_.edges[e1].v1],
               &a2 = scene_.vertices[scene_.edges[e2].v0], &b2 = scene_.vertices[scene_.edges[e2].v1];
    const Vec3 d1 = b1 - a1, d2 = b2 - a2;
    std::vector<Vec3> ends{a1, b1, a2, b2};
    const Vec3 c12 = d1.cross(d2);
    if (c12.norm() > 1e-9 * d1.norm() * d2.norm())
      ends.push_back(a1 + d1 * ((a2 - a1).cross(d2).dot(c12) / c12.squaredNorm()));
    Bounds3 seed;
    for (const Vec3& q : ends) seed.extend(q);
    const double tol = kTol * scale_;
    // Where the line from q through o meets segment a..b strictly inside: lambda (0 at q, 1 at o),
    // else NaN.
    auto meet = [&](const Vec3& q, const Vec3& o, const Vec3& a, const Vec3& b) {
      const Vec3 r = o - q;
      const double sa = r.cross(a - q).dot(n), sb = r.cross(b - q).dot(n);
      const double lim = kTol * r.norm() * (b - a).norm();
      if (!((sa > lim && sb < -lim) || (sa < -lim && sb > lim))) return std::numeric_limits<double>::quiet_NaN();
      const Vec3 y = a + (b - a) * (sa / (sa - sb));
      return (y - q).dot(r) / r.squaredNorm();
    };
    auto off_segment = [&](const Vec3& o, const Vec3& a, const Vec3& b) {
      const Vec3 dd = b - a;
      const double u = std::clamp((o - a).dot(dd) / dd.squaredNorm(), 0.0, 1.0);
      return (a + u * dd - o).norm() > tol;
    };
    for (size_t c = 0; c + 1 < xs.size(); c += 2) {
      const Vec3 qa = xs[c].second, qb = xs[c + 1].second, dq = qb - qa;
      if (!(xs[c + 1].first > xs[c].first) || !(dq.norm() > 1e-12 * scale_)) continue;
      for (const auto& [x, o] : piercing_points(n, d, seed, qa, qb, s)) {
        if (x == e1 || x == e2 || share_vertex(x, e1) || share_vertex(x, e2)) continue;
        // o on e1 or e2 (an edge of a touching object through an end of the pair, books side by
        // side): the rays through it are the non-emitter EV wedges of that end, or graze the edge.
        if (!off_segment(o, a1, b1) || !off_segment(o, a2, b2)) continue;
        std::vector<double> us = chord_params_through(o, qa, dq, n, ends);
        // ... and where it lies in the plane of a polygon at x: between those, the plane of x and
        // the line supports x's object or not (x' bounds the strip only as a silhouette).
        for (PolygonId f : scene_.edges[x].polygons) {
          const Polygon& pf = scene_.polygons[f];
          const double fa = pf.normal.dot(qa) - pf.offset, fb = pf.normal.dot(qb) - pf.offset;
          if ((fa > 0) != (fb > 0) && fa != fb) us.push_back(fa / (fa - fb));
        }
        std::sort(us.begin(), us.end());
        const Vec3 &xa = scene_.vertices[scene_.edges[x].v0], &xb = scene_.vertices[scene_.edges[x].v1];
        for (size_t i = 0; i + 1 < us.size(); ++i) {
          const Vec3 g0 = qa + dq * us[i], g1 = qa + dq * us[i + 1];
          if ((g1 - g0).norm() <= 1e-12 * scale_) continue;
          const Vec3 qm = 0.5 * (g0 + g1);
          const double l1 = meet(qm, o, a1, b1), l2 = meet(qm, o, a2, b2);
          if (!(l1 > 0) || !(l2 > 0)) continue;
          const Vec3 nx = (o - qm).cross(xb - xa);
          if (!(nx.norm() > 0) || !plane_supports_edge(scene_, x, nx.normalized(), nx.normalized().dot(o), kTol))
            continue;
          Wedge w;
          w.generator.type = SurfaceType::EEE;
          w.generator.emitter = k_;
          w.generator.ids = {e1, e2, x};
          w.gen_a = g0, w.gen_b = g1;
          w.blk_a = w.blk_b = o;
          w.far_edge = true;
          w.far_a = l1 >= l2 ? a1 : a2, w.far_b = l1 >= l2 ? b1 : b2;
          w.normal = n, w.offset = d;
          w.emitter_side = 0;
          out.push_back(w);
        }
      }
    }
  }

  // Rays of f's plane from the chord qa..qb that touch f and pass through the point o where an
  // edge of another polygon pierces the plane (an end of that polygon's cut). Where polygons
  // crossing the plane leave only a window between their cuts (a chair's back post between the
  // seat and the back: the rays from the chord's ends through f are all hidden), the rays seen
  // from a point P of the plane that touch f and reach the chord form a range bounded by rays
  // through a window's end, not by rays through f's corners or from the chord's ends; without
  // these fans the face-plane event has gaps on the receivers beyond. Each fan takes the chord
  // points whose line through o meets f, the emitter-edge x vertex form (origins on the chord,
  // through o), cast as the other face-plane wedges.
  void occluder_fans(PolygonId f, const Vec3& qa, const Vec3& qb, Scratch& s, std::vector<Wedge>& out) const {
    const Polygon& p = scene_.polygons[f];
    const double tol = kTol * scale_;
    Bounds3 seed;
    std::vector<Vec3> corners;
    for (VertexId v : p.vertices) seed.extend(scene_.vertices[v]), corners.push_back(scene_.vertices[v]);
    const Vec3 dq = qb - qa;
    for (const auto& [e, o] : piercing_points(p.normal, p.offset, seed, qa, qb, s)) {
      // u of the chord point whose line through o passes f's corner c (lines in the plane).
      std::vector<double> us = chord_params_through(o, qa, dq, p.normal, corners);
      std::sort(us.begin(), us.end());
      auto meets_f = [&](const Vec3& q) {  // does the line q..o pass through f (not just touch it)?
        const Vec3 n = (o - q).cross(p.normal);
        bool pos = false, neg = false;
        for (VertexId c : p.vertices) {
          const double d = n.dot(scene_.vertices[c] - o);
          pos |= d > tol * n.norm(), neg |= d < -tol * n.norm();
        }
        return pos && neg;
      };
      for (size_t i = 0; i + 1 < us.size(); ++i) {
        const Vec3 g0 = qa + dq * us[i], g1 = qa + dq * us[i + 1];
        if ((g1 - g0).norm() <= 1e-12 * scale_ || !meets_f(0.5 * (g0 + g1))) continue;
        Wedge w;
        w.generator.type = SurfaceType::NonEmitterEV;
        w.generator.emitter = k_;
        w.generator.ids = {-1, e, f};
        w.gen_a = g0, w.gen_b = g1;
        w.blk_a = w.blk_b = o;
        w.normal = p.normal, w.offset = p.offset;
        w.emitter_side = 0;
        out.push_back(w);
      }
    }
  }

 private:
  double height(const Vec3& x) const { return em_.normal.dot(x) - em_.offset; }
  bool share_vertex(EdgeId a, EdgeId b) const {
    const Edge &x = scene_.edges[a], &y = scene_.edges[b];
    return x.v0 == y.v0 || x.v0 == y.v1 || x.v1 == y.v0 || x.v1 == y.v1;
  }

  // The edges piercing plane n.x = offset strictly between their ends in front of the emitter,
  // with the points o where they do, among the polygons near the rays from the chord qa..qb
  // through the plane's content (its box `seed`). Those rays go on beyond it to the scene's
  // bounds, and an edge piercing the plane anywhere along them (a box's edge far below a face)
  // can end a window; such a fan, cut by the scene's box, lies in the section of the plane by
  // that box, whose corners are where the plane meets the box's 12 edges (the points where the
  // rays through the seed's corners leave the scene are not enough: the fan's far side runs along
  // the box's faces, round its corners), so the search box holds that section.
  std::vector<std::pair<EdgeId, Vec3>> piercing_points(const Vec3& n, double offset, Bounds3 box, const Vec3& qa,
                                                       const Vec3& qb, Scratch& s) const {
    const double tol = kTol * scale_;
    auto side = [&](const Vec3& x) { return n.dot(x) - offset; };
    const double pad = box.extent();
    box.extend(qa), box.extend(qb);
    box.lo -= Vec3::Constant(pad), box.hi += Vec3::Constant(pad);
    const Bounds3 sb = scene_.bounds();
    for (int a = 0; a < 3; ++a)
      for (int c = 0; c < 4; ++c) {  // the 4 edges of the scene box along axis a
        Vec3 lo = sb.lo, hi;
        lo[(a + 1) % 3] = c & 1 ? sb.hi[(a + 1) % 3] : sb.lo[(a + 1) % 3];
        lo[(a + 2) % 3] = c & 2 ? sb.hi[(a + 2) % 3] : sb.lo[(a + 2) % 3];
        hi = lo, hi[a] = sb.hi[a];
        const double hl = side(lo), hh = side(hi);
        if (hl == 0) box.extend(lo);
        if (hh == 0) box.extend(hi);
        if ((hl < 0 && hh > 0) || (hl > 0 && hh < 0)) box.extend(Vec3(lo + (hi - lo) * (hl / (hl - hh))));
      }
    edges_of_polygons_in_box(scene_, grid_, box, s.stamp, s.query, s.polygons, s.edges);
    std::vector<std::pair<EdgeId, Vec3>> out;
    for (EdgeId e : s.edges) {
      const Vec3 &a = scene_.vertices[scene_.edges[e].v0], &b = scene_.vertices[scene_.edges[e].v1];
      const double ha = side(a), hb = side(b);
      if (std::abs(ha) <= tol || std::abs(hb) <= tol || (ha > 0) == (hb > 0)) continue;
      const Vec3 o = a + (b - a) * (ha / (ha - hb));
      // In the box, with the grid or without (the same fans either way).
      if (height(o) <= front_eps_ || !(o.array() >= box.lo.array()).all() || !(o.array() <= box.hi.array()).all())
        continue;
      out.push_back({e, o});
    }
    return out;
  }

  // 0, 1 and the u in (0, 1) of the chord points qa + u dq whose line through o passes each of
  // `points` (lines in the plane of normal n).
  static std::vector<double> chord_params_through(const Vec3& o, const Vec3& qa, const Vec3& dq, const Vec3& n,
                                                  const std::vector<Vec3>& points) {
    std::vector<double> us{0.0, 1.0};
    for (const Vec3& c : points) {
      const Vec3 oc = c - o;
      const double den = dq.cross(oc).dot(n);
      if (std::abs(den) <= 1e-15 * dq.norm() * oc.norm()) continue;
      const double u = (o - qa).cross(oc).dot(n) / den;
      if (u > 0 && u < 1) us.push_back(u);
    }
    return us;
  }

  // Polygons in the voxels of the pyramid (v, emitter) and of its extension beyond v to the
  // scene bounds: the grid's candidates of the two pyramids' bounding boxes.
  void candidates(const Vec3& pv, double hv, Scratch& s) const {
    s.polygons.clear();
    if (!grid_) {
      for (PolygonId p = 0; p < PolygonId(scene_.polygons.size()); ++p) s.polygons.push_back(p);
      return;
    }
    if (s.stamp.size() != grid_->polygon_count()) s.stamp.assign(grid_->polygon_count(), 0), s.query = 0;
    Bounds3 near, far;
    near.extend(pv), far.extend(pv);
    const double reach = 4 * scale_;
    for (const Vec3& q : em_.vertices) {
      near.extend(q);
      const Vec3 d = pv - q;
      // Beyond v the pyramid widens; beyond the scene nothing is met. A ray leaving v away from
      // the emitter rises (height grows linearly), so `reach` of the scene size passes the box.
      far.extend(pv + d * (reach / std::max(d.norm(), 1e-300)));
    }
    (void)hv;
    grid_->polygons_in_box(near, s.stamp, s.query, s.polygons);
    grid_->polygons_in_box(far, s.stamp, s.query, s.more);
    s.polygons.insert(s.polygons.end(), s.more.begin(), s.more.end());
    std::sort(s.polygons.begin(), s.polygons.end());
    s.polygons.erase(std::unique(s.polygons.begin(), s.polygons.end()), s.polygons.end());
  }

  // Conservative: false only when the polygon lies outside one bounding plane of the pyramid
  // (apex v, base the convex emitter) and outside one of its reflection through v.
  bool in_pyramid(const Polygon& p, const Vec3& pv, double hv) const {
    if (!convex_) return true;
    const int m = int(em_.vertices.size());
    const double tol = 1e-9 * scale_;
    auto outside = [&](double sign) {
      // sign +1: the pyramid towards the emitter (0 <= height <= hv); -1 its extension beyond v.
      for (int i = 0; i < m; ++i) {
        Vec3 n = (em_.vertices[i] - pv).cross(em_.vertices[em_.next(i)] - pv);
        const double nn = n.norm();
        if (nn == 0) continue;
        n /= nn;
        if (n.dot(centroid_ - pv) < 0) n = -n;
        n *= sign;
        bool all_out = true;
        for (VertexId q : p.vertices)
          if (n.dot(scene_.vertices[q] - pv) >= -tol) {
            all_out = false;
            break;
          }
        if (all_out) return true;
      }
      bool all_out = true;
      for (VertexId q : p.vertices) {
        const double h = height(scene_.vertices[q]);
        if (sign > 0 ? (h >= -tol && h <= hv + tol) : h >= hv - tol) {
          all_out = false;
          break;
        }
      }
      return all_out;
    };
    return !(outside(1.0) && outside(-1.0));
  }

  // Does v lie inside a polygon of another object (a D0 contact: a book's corner on the table)?
  // Every line through v and the emitter then crosses that polygon at v, so whatever lies beyond
  // v is hidden from the emitter along the line: no event of v is visible. (Only strictly inside,
  // by a margin: on the polygon's boundary a line may pass.)
  bool embedded(VertexId v, const Vec3& pv, const std::vector<PolygonId>& polygons) const {
    const double tol = 1e-9 * scale_;
    const auto& at_v = adj_.vertex_polygons[v];
    for (PolygonId pid : polygons) {
      if (std::find(at_v.begin(), at_v.end(), pid) != at_v.end()) continue;
      const Polygon& p = scene_.polygons[pid];
      if (std::abs(p.normal.dot(pv) - p.offset) > tol) continue;
      const Vec3 u = (std::abs(p.normal.x()) < 0.6 ? Vec3::UnitX() : Vec3::UnitY()).cross(p.normal).normalized();
      const Vec3 w = p.normal.cross(u);
      const size_t n = p.vertices.size();
      int winding = 0;
      bool near_boundary = false;
      for (size_t i = 0; i < n; ++i) {
        const Vec3 a3 = scene_.vertices[p.vertices[i]] - pv, b3 = scene_.vertices[p.vertices[(i + 1) % n]] - pv;
        const Vec2 a(a3.dot(u), a3.dot(w)), b(b3.dot(u), b3.dot(w));
        const Vec2 ab = b - a;
        const double len = ab.norm();
        const double cr = a.x() * b.y() - a.y() * b.x();  // twice the signed area of (v, a, b)
        const double along = -a.dot(ab);
        if (len > 0 && std::abs(cr) <= 1e3 * tol * len && along >= -1e3 * tol * len &&
            along <= len * len + 1e3 * tol * len)
          near_boundary = true;
        if (a.y() <= 0 && b.y() > 0 && cr > 0)
          ++winding;
        else if (a.y() > 0 && b.y() <= 0 && cr < 0)
          --winding;
      }
      if (winding != 0 && !near_boundary) return true;
    }
    return false;
  }

  // The central projection through v of x onto the emitter plane.
  Vec3 project(const Vec3& pv, double hv, const Vec3& x) const { return pv + (x - pv) * (hv / (hv - height(x))); }

  void pair(VertexId v, const Vec3& pv, double hv, EdgeId e, Scratch& scratch, std::vector<Wedge>& out) const {
    const Vec3 a = scene_.vertices[scene_.edges[e].v0], b = scene_.vertices[scene_.edges[e].v1];
    const double ha = height(a), hb = height(b);
    if (ha <= front_eps_ && hb <= front_eps_) return;  // behind the emitter: lights nothing
    Vec3 n = (a - pv).cross(b - pv);
    if (n.norm() <= 1e-12 * (a - pv).norm() * (b - pv).norm()) return;  // v on e's line
    n.normalize();
    double d = n.dot(pv);
    // A plane of a polygon at v (e in its plane): the face seen edge-on (NOTES §1). Every line
    // of the plane through v and the emitter chord is an event line where it leaves v outside
    // the face (beyond v the face projects to a segment whose end is v'), whatever e it meets;
    // one wedge per face plane at v.
    // (Decided by distances to the polygon's plane, not by comparing normals: far from the
    // origin the cross product of rounded differences is off by more than 1e-12.)
    PolygonId face = -1;
    for (PolygonId f : adj_.vertex_polygons[v]) {
      const Polygon& p = scene_.polygons[f];
      if (std::abs(p.normal.dot(a) - p.offset) <= 1e-9 * scale_ &&
          std::abs(p.normal.dot(b) - p.offset) <= 1e-9 * scale_) {
        face = f;
        break;
      }
    }
    if (face >= 0) {
      n = scene_.polygons[face].normal.dot(n) >= 0 ? scene_.polygons[face].normal : Vec3(-scene_.polygons[face].normal);
      d = n.dot(pv);
    }
    // The chord of the emitter cut by the plane (v, e).
    const std::vector<std::pair<double, Vec3>> xs = chord(n, d);
    if (xs.empty()) return;  // the plane misses the emitter
    const Vec3 dl = n.cross(em_.normal);
    if (face >= 0) {
      if (std::find(scratch.faces_done.begin(), scratch.faces_done.end(), face) != scratch.faces_done.end()) return;
      scratch.faces_done.push_back(face);
      face_plane(v, pv, hv, e, face, n, d, dl, xs, out);
      return;
    }
    const Vec3 de = b - a;
    // The line from q on the chord through v meets e's line at t(q); its pole is the q whose line
    // through v is parallel to e.
    auto t_of = [&](const Vec3& q) {
      const Vec3 dq = q - pv;
      const double den = dq.cross(de).dot(n);
      return den == 0 ? std::numeric_limits<double>::quiet_NaN() : (a - pv).cross(dq).dot(n) / den;
    };
    const double den_inf = em_.normal.dot(de);
    const bool has_pole = std::abs(den_inf) > 1e-12 * de.norm();
    const double u_pole = has_pole ? dl.dot(Vec3(pv + de * (-hv / den_inf))) : 0;
    const bool edge_supported = plane_supports_edge(scene_, e, n, d, kTol);
    if (!edge_supported) return;
    // A piece of the chord between two crossings, split at the pole; an end at the pole is flagged.
    struct Piece {
      Vec3 q0, q1;
      bool pole0 = false, pole1 = false;
    };
    for (size_t c = 0; c + 1 < xs.size(); c += 2) {
      std::vector<Piece> pieces;
      const auto& [ua, qa] = xs[c];
      const auto& [ub, qb] = xs[c + 1];
      if (!(ub > ua)) continue;
      if (has_pole && u_pole > ua && u_pole < ub) {
        const Vec3 qp = qa + (qb - qa) * ((u_pole - ua) / (ub - ua));
        pieces.push_back({qa, qp, false, true}), pieces.push_back({qp, qb, true, false});
      } else {
        pieces.push_back({qa, qb});
      }
      for (const Piece& pc : pieces) {
        const Vec3 &q0 = pc.q0, &q1 = pc.q1;
        double t0 = pc.pole0 ? 0 : t_of(q0), t1 = pc.pole1 ? 0 : t_of(q1);
        const double tm = t_of(0.5 * (q0 + q1));
        if (!std::isfinite(tm)) continue;
        // An end at the pole maps to t = +-infinity; t is monotone on the piece, so the side is
        // the one the midpoint lies on from the other end. The pole's own t is never evaluated:
        // it is ill-conditioned there, and the rounded pole may give a huge t of either sign (far
        // from the origin it gave the wrong one, and the wedges depended on a translation).
        if (pc.pole0 || !std::isfinite(t0) || std::abs(t0) > 1e12) t0 = tm > t1 ? 1e12 : -1e12;
        if (pc.pole1 || !std::isfinite(t1) || std::abs(t1) > 1e12) t1 = tm > t0 ? 1e12 : -1e12;
        double lo = std::max(0.0, std::min(t0, t1)), hi = std::min(1.0, std::max(t0, t1));
        // The part of e in front of the emitter.
        if (hb != ha) {
          const double tf = (front_eps_ - ha) / (hb - ha);
          if (hb > ha)
            lo = std::max(lo, tf);
          else
            hi = std::min(hi, tf);
        } else if (ha <= front_eps_) {
          continue;
        }
        if (!(hi - lo > 1e-12)) continue;
        const Vec3 elo = a + lo * de, ehi = a + hi * de, emid = a + 0.5 * (lo + hi) * de;
        const double hm = height(emid);
        if (std::abs(hm - hv) <= 1e-12 * scale_) continue;
        const Vec3 glo = project(pv, hv, elo), ghi = project(pv, hv, ehi);
        if (!glo.allFinite() || !ghi.allFinite() || (ghi - glo).norm() <= 1e-12 * scale_) continue;
        if (!(resting_ && (*resting_)[v]) && !plane_supports_vertex(scene_, adj_, v, n, d, kTol) &&
            !silhouette_vertex_from(scene_, adj_, v, glo) && !silhouette_vertex_from(scene_, adj_, v, ghi) &&
            !silhouette_vertex_from(scene_, adj_, v, 0.5 * (glo + ghi)))
          continue;
        Wedge w = make_wedge(v, e, pv, n, d, glo, ghi);
        if (hm > hv) {  // v between the emitter and e: the event lies beyond e
          w.far_edge = true;
          w.far_a = elo, w.far_b = ehi;
        }
        out.push_back(w);
      }
    }
  }

  // The face-plane wedges of v: the chord intervals, split where the lines through v along the
  // in-plane edges at v meet the chord, keeping the pieces whose rays leave v outside the faces.
  void face_plane(VertexId v, const Vec3& pv, double hv, EdgeId e, PolygonId face, const Vec3& n, double d,
                  const Vec3& dl, const std::vector<std::pair<double, Vec3>>& xs, std::vector<Wedge>& out) const {
    std::vector<double> cuts;
    for (EdgeId ev : adj_.vertex_edges[v]) {
      const Edge& ed = scene_.edges[ev];
      const Vec3 dir = scene_.vertices[ed.v0 == v ? ed.v1 : ed.v0] - pv;
      const double den = em_.normal.dot(dir);
      if (std::abs(n.dot(dir)) > 1e-9 * dir.norm() || std::abs(den) <= 1e-12 * dir.norm()) continue;
      cuts.push_back(dl.dot(Vec3(pv + dir * (-hv / den))));
    }
    // Does the ray from q through v continue into a polygon at v lying in the plane?
    auto enters_face = [&](const Vec3& q) {
      const Vec3 r = pv - q;
      for (PolygonId f : adj_.vertex_polygons[v]) {
        const Polygon& p = scene_.polygons[f];
        if (std::abs(std::abs(p.normal.dot(n)) - 1) > 1e-9) continue;
        const size_t m = p.vertices.size();
        for (size_t i = 0; i < m; ++i) {
          if (p.vertices[i] != v) continue;
          const Vec3 en = scene_.vertices[p.vertices[(i + 1) % m]] - pv,
                     ep = scene_.vertices[p.vertices[(i + m - 1) % m]] - pv;
          auto angle = [&](const Vec3& x) {
            const double a = std::atan2(en.cross(x).dot(p.normal), en.dot(x));
            return a < 0 ? a + 2 * M_PI : a;
          };
          const double ar = angle(r);
          if (ar > 1e-12 && ar < angle(ep) - 1e-12) return true;
        }
      }
      return false;
    };
    for (size_t c = 0; c + 1 < xs.size(); c += 2) {
      std::vector<double> us{xs[c].first, xs[c + 1].first};
      for (double u : cuts)
        if (u > us[0] && u < xs[c + 1].first) us.push_back(u);
      std::sort(us.begin(), us.end());
      const Vec3 qa = xs[c].second, qb = xs[c + 1].second;
      const double ua = xs[c].first, ub = xs[c + 1].first;
      if (!(ub > ua)) continue;
      auto at = [&](double u) { return Vec3(qa + (qb - qa) * ((u - ua) / (ub - ua))); };
      for (size_t i = 0; i + 1 < us.size(); ++i) {
        const Vec3 g0 = at(us[i]), g1 = at(us[i + 1]);
        if ((g1 - g0).norm() <= 1e-12 * scale_ || enters_face(0.5 * (g0 + g1))) continue;
        if (!plane_supports_vertex(scene_, adj_, v, n, d, kTol) && !silhouette_vertex_from(scene_, adj_, v, g0) &&
            !silhouette_vertex_from(scene_, adj_, v, g1) && !silhouette_vertex_from(scene_, adj_, v, 0.5 * (g0 + g1)))
          continue;
        out.push_back(make_wedge(v, e, pv, n, d, g0, g1));
        out.back().generator.ids[2] = face;
      }
    }
  }

  Wedge make_wedge(VertexId v, EdgeId e, const Vec3& pv, const Vec3& n, double d, const Vec3& g0,
                   const Vec3& g1) const {
    Wedge w;
    w.generator.type = SurfaceType::NonEmitterEV;
    w.generator.emitter = k_;
    w.generator.ids = {v, e, -1};
    w.gen_a = g0, w.gen_b = g1;
    w.blk_a = w.blk_b = pv;
    w.normal = n, w.offset = d;
    w.emitter_side = 0;  // the plane cuts the emitter: never maximal
    return w;
  }

  const Scene& scene_;
  const SceneAdjacency& adj_;
  const VoxelGrid* grid_;
  const Emitter& em_;
  EmitterId k_;
  const std::vector<char>* resting_;  // vertices resting on another object's edge, or null
  double scale_ = 1, front_eps_ = 0;
  Vec3 centroid_;
  bool convex_ = true;
};

}  // namespace

struct CoplanarPairFans::Impl {
  Finder finder;
  tbb::enumerable_thread_specific<Scratch> scratch;
};

CoplanarPairFans::CoplanarPairFans(const Scene& scene, const SceneAdjacency& adj, const VoxelGrid* grid, EmitterId k)
    : impl_(std::make_unique<Impl>(Impl{Finder(scene, adj, grid, k, nullptr), {}})) {}
CoplanarPairFans::~CoplanarPairFans() = default;

void CoplanarPairFans::fans(EdgeId e1, EdgeId e2, const Vec3& n, double d, std::vector<Wedge>& out) const {
  impl_->finder.pair_fans(e1, e2, n, d, impl_->scratch.local(), out);
}

std::vector<Wedge> nonemitter_ev_wedges(const Scene& scene, const SceneAdjacency& adj, const VoxelGrid* grid,
                                        EmitterId k, int first_surface_id, NonEmitterEvCounts* counts,
                                        const std::vector<char>* resting) {
  const Finder finder(scene, adj, grid, k, resting);
  const Emitter& em = scene.emitters[k];
  const double front_eps = 1e-9 * std::max(1e-300, scene.bounds().extent());
  const size_t nv = scene.vertices.size();
  std::vector<std::vector<Wedge>> per(nv);
  std::vector<long> examined(nv, -1);
  tbb::enumerable_thread_specific<Scratch> scratch;
  tbb::parallel_for(tbb::blocked_range<size_t>(0, nv, 64), [&](const tbb::blocked_range<size_t>& r) {
    Scratch& s = scratch.local();
    for (size_t v = r.begin(); v < r.end(); ++v) {
      if (adj.vertex_edges[v].empty()) continue;
      if (!(em.normal.dot(scene.vertices[v]) - em.offset > front_eps)) continue;
      examined[v] = finder.vertex(VertexId(v), s, per[v]);
    }
  });
  std::vector<Wedge> out;
  NonEmitterEvCounts c;
  auto append = [&](std::vector<Wedge>& ws) {
    for (Wedge& w : ws) {
      w.generator.surface = first_surface_id + int(out.size());
      out.push_back(std::move(w));
    }
  };
  for (size_t v = 0; v < nv; ++v) {
    if (examined[v] < 0) continue;
    ++c.vertices;
    c.edges_examined += examined[v];
    append(per[v]);
  }
  std::vector<Wedge> fills;
  Scratch fill_scratch;
  for (PolygonId f = 0; f < PolygonId(scene.polygons.size()); ++f) finder.face_fill(f, fill_scratch, fills);
  append(fills);
  c.surfaces = long(out.size());
  if (counts) *counts = c;
  return out;
}

}  // namespace penumbra

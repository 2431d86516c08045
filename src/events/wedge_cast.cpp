#include "events/wedge_cast.h"

#include <algorithm>
#include <cmath>

#include "geometry/polygon.h"
#include "geometry/predicates.h"

namespace penumbra {
namespace {

// 2-D frame of the wedge plane, centred at the projection centre.
struct PlaneFrame {
  Vec3 c, u, v;
  PlaneFrame(const Vec3& centre, const Vec3& n) : c(centre) {
    u = (std::abs(n.x()) < 0.6 ? Vec3::UnitX() : Vec3::UnitY()).cross(n).normalized();
    v = n.cross(u);
  }
  Vec2 to2(const Vec3& x) const { return {(x - c).dot(u), (x - c).dot(v)}; }
  Vec3 to3(const Vec2& p) const { return c + p.x() * u + p.y() * v; }
};

// Keeps the part of segment [a, b] with side(x) = cross(dir, x - p) * sign >= 0.
bool clip_segment(Vec2& a, Vec2& b, const Vec2& p, const Vec2& dir, double sign) {
  const double fa = sign * cross2(dir, a - p), fb = sign * cross2(dir, b - p);
  if (fa < 0 && fb < 0) return false;
  if (fa < 0)
    a = a + (b - a) * (fa / (fa - fb));
  else if (fb < 0)
    b = b + (a - b) * (fb / (fb - fa));
  return true;
}

// Cuts a (possibly non-convex) polygon by a plane into segments along the intersection line.
// Vertices on the plane count as on the side `on_side` (+1 / -1: a symbolic perturbation of the
// plane towards the other side), so touching contacts give no zero-length pieces and every
// crossing is counted once. Returns whether a vertex lay on the plane (the perturbation mattered).
bool plane_cut(const Scene& scene, const Polygon& p, const Vec3& n, double d, double tol, int on_side, CastScratch& s,
               std::vector<std::pair<Vec3, Vec3>>& out) {
  const size_t m = p.vertices.size();
  bool pos = false, neg = false, touched = false;
  std::vector<double>& h = s.heights;
  h.resize(m);
  auto positive = [on_side](double x) { return x > 0 || (x == 0 && on_side > 0); };
  for (size_t i = 0; i < m; ++i) {
    h[i] = n.dot(scene.vertices[p.vertices[i]]) - d;
    if (std::abs(h[i]) <= tol) h[i] = 0, touched = true;
    (positive(h[i]) ? pos : neg) = true;
  }
  if (!pos || !neg) return touched;
  const Vec3 dir = n.cross(p.normal);
  if (dir.squaredNorm() < 1e-24) return touched;  // parallel planes (cannot cross, kept for safety)
  std::vector<std::pair<double, Vec3>>& xs = s.crossings;
  xs.clear();
  for (size_t i = 0; i < m; ++i) {
    const size_t j = (i + 1) % m;
    if (positive(h[i]) == positive(h[j])) continue;
    const Vec3 a = scene.vertices[p.vertices[i]], b = scene.vertices[p.vertices[j]];
    const Vec3 x = h[i] == 0 ? a : (h[j] == 0 ? b : Vec3(a + (b - a) * (h[i] / (h[i] - h[j]))));
    xs.push_back({dir.dot(x), x});
  }
  std::sort(xs.begin(), xs.end(), [](const auto& a, const auto& b) { return a.first < b.first; });
  for (size_t i = 0; i + 1 < xs.size(); i += 2)
    if (xs[i + 1].first > xs[i].first) out.push_back({xs[i].second, xs[i + 1].second});
  return touched;
}

// Does the blocker vertex of an emitter-edge x vertex wedge lie strictly inside polygon p (within
// tol of its plane), whose plane is not the wedge's: every ray of the wedge crosses p there.
bool rests_inside(const Scene& scene, PolygonId pid, const Wedge& w, double tol) {
  const Polygon& p = scene.polygons[pid];
  const Vec3& v = w.blk_a;
  if (std::abs(p.normal.dot(v) - p.offset) > tol || std::abs(p.normal.dot(w.normal)) >= 1 - 1e-12) return false;
  const DropAxisFrame fr(p.normal);
  std::vector<Vec2> q;
  for (VertexId x : p.vertices) q.push_back(fr.to2(scene.vertices[x]));
  const Vec2 v2 = fr.to2(v);
  if (point_in_polygon(q, v2) != PolygonSide::Inside) return false;
  // On an edge of p within tol (a vertex resting on another object's edge, a point where an
  // edge pierces a plane): on the outline, not inside, whichever side rounding put it.
  for (size_t i = 0; i < q.size(); ++i) {
    const Vec2 a = q[i], d = q[(i + 1) % q.size()] - a;
    const double t = std::clamp((v2 - a).dot(d) / std::max(d.squaredNorm(), 1e-300), 0.0, 1.0);
    if ((a + t * d - v2).norm() <= tol) return false;
  }
  return true;
}

}  // namespace

WedgeCaster::WedgeCaster(const Scene& scene, const SceneAdjacency& adj, const VoxelGrid* grid)
    : scene_(scene), adj_(adj), grid_(grid) {
  for (const Polygon& p : scene.polygons)
    for (VertexId v : p.vertices) box_.extend(scene.vertices[v]);
  scale_ = std::max(1e-300, box_.extent());
  const Vec3 pad = Vec3::Constant(1e-6 * scale_);
  box_.lo -= pad, box_.hi += pad;
}

bool WedgeCaster::incident(const Wedge& w, PolygonId p) const {
  if (w.generator.type == SurfaceType::NonEmitterEV && w.generator.ids[2] >= 0) {
    // A face-plane wedge: its rays run in the plane of polygon ids[2] and graze the polygons
    // around it along its outline; a fan (ids[0] = -1) also touches the polygons of its edge
    // ids[1] (the face's own edge, or the edge pierced at the point the rays pass through).
    for (VertexId v : scene_.polygons[w.generator.ids[2]].vertices) {
      const auto& l = adj_.vertex_polygons[v];
      if (std::find(l.begin(), l.end(), p) != l.end()) return true;
    }
    if (w.generator.ids[0] < 0) {
      const auto& q = scene_.edges[w.generator.ids[1]].polygons;
      return std::find(q.begin(), q.end(), p) != q.end();
    }
    return false;
  }
  if (w.generator.type == SurfaceType::NonEmitterEV) {  // the rays touch v and e
    const auto& l = adj_.vertex_polygons[w.generator.ids[0]];
    const auto& q = scene_.edges[w.generator.ids[1]].polygons;
    return std::find(l.begin(), l.end(), p) != l.end() || std::find(q.begin(), q.end(), p) != q.end();
  }
  if (w.generator.type == SurfaceType::EEE) {  // a coplanar pair's fan: over e1, e2, through x's piercing point
    for (int i = 0; i <= 2; ++i)
      for (PolygonId q : scene_.edges[w.generator.ids[i]].polygons)
        if (q == p) return true;
    return false;
  }
  if (w.generator.type == SurfaceType::EeEE) {  // the rays touch the crossing of e1 and e2
    for (int i = 1; i <= 2; ++i)
      for (PolygonId q : scene_.edges[w.generator.ids[i]].polygons)
        if (q == p) return true;
    return false;
  }
  if (w.point_generator()) {
    for (PolygonId q : scene_.edges[w.generator.ids[1]].polygons)
      if (q == p) return true;
    return false;
  }
  const auto& l = adj_.vertex_polygons[w.generator.ids[1]];
  return std::find(l.begin(), l.end(), p) != l.end();
}

void WedgeCaster::regions(const Wedge& w, std::vector<std::vector<Vec3>>& out) const {
  out.clear();
  const double far = 4 * scale_;
  auto extend = [&](const Vec3& from, const Vec3& through) {
    return Vec3(through + (through - from).normalized() * far);
  };
  auto clip_to_box = [&](std::vector<Vec3> poly) {
    for (int a = 0; a < 3 && poly.size() >= 3; ++a) {
      poly = clip_polygon_to_halfspace(poly, Vec3::Unit(a), box_.lo[a]);
      if (poly.size() >= 3) poly = clip_polygon_to_halfspace(poly, -Vec3::Unit(a), -box_.hi[a]);
    }
    if (poly.size() >= 3) out.push_back(std::move(poly));
  };
  if (w.point_generator()) {
    clip_to_box({w.gen_a, extend(w.gen_a, w.blk_a), extend(w.gen_a, w.blk_b)});
  } else {
    clip_to_box({w.gen_a, w.gen_b, w.blk_a});
    clip_to_box({w.blk_a, extend(w.gen_b, w.blk_a), extend(w.gen_a, w.blk_a)});
  }
}

void WedgeCaster::cast(const Wedge& w, CastScratch& s, CastCounters& counters, std::vector<EventSegment>& out) const {
  ++counters.wedges;
  // 1. Candidates: the voxel grid's polygons along the wedge (or every polygon).
  s.candidates.clear();
  if (grid_) {
    if (s.stamp.size() != grid_->polygon_count()) s.stamp.assign(grid_->polygon_count(), 0), s.query = 0;
    std::vector<std::vector<Vec3>>& regs = s.regions;
    regions(w, regs);
    for (size_t r = 0; r < regs.size(); ++r) {
      // Both regions of an EV wedge share one stamp pass so each polygon is listed once.
      if (r == 0) {
        grid_->polygons_near_convex_polygon(regs[r], w.normal, s.stamp, s.query, s.candidates);
      } else {
        s.more.clear();
        --s.query;  // reuse the same query stamp: already listed polygons are skipped
        grid_->polygons_near_convex_polygon(regs[r], w.normal, s.stamp, s.query, s.more);
        s.candidates.insert(s.candidates.end(), s.more.begin(), s.more.end());
      }
    }
    std::sort(s.candidates.begin(), s.candidates.end());
  } else {
    for (PolygonId p = 0; p < PolygonId(scene_.polygons.size()); ++p) s.candidates.push_back(p);
  }

  // 2. Wedge/polygon intersections, clipped to the wedge's ray family, in the wedge plane, and
  // 3. the 2-D visibility along the rays — once with vertices on the wedge plane counted on its
  // positive side, and, where a candidate polygon touches the plane (an edge or face of another
  // object lying in it: coplanar blockers, a face seen edge-on), once more with them on the
  // negative side. The two are the limits seen from either side of the plane: a polygon lying
  // behind the plane along one of its edges blocks the rays on one side only, so the event is
  // where either side sees it (the union of the two; an extra edge where nothing changes only
  // splits a face).
  // A blocker vertex resting strictly inside another object's polygon (a box standing on a
  // table, one box on another): every ray of the wedge crosses that polygon at the vertex, a
  // contact that ends the event (NOTES §1: only the visible part is an event). Its cut passes
  // through the projection centre, so the 2-D step would see it on one ray only.
  if (!w.point_generator())
    for (PolygonId pid : s.candidates)
      if (!incident(w, pid) && rests_inside(scene_, pid, w, 1e-9 * scale_)) return;
  const bool touched = collect_pieces(w, +1, s);
  counters.polygons_tested += s.tested;
  counters.segments += long(s.pieces.size());
  counters.max_segments = std::max(counters.max_segments, long(s.pieces.size()));
  s.runs.clear();
  visible_runs(w, s, s.runs);
  if (touched) {
    collect_pieces(w, -1, s);
    s.other_runs.clear();
    visible_runs(w, s, s.other_runs);
    // Keep of the second side only the t not already seen on the same receiver.
    const size_t first = s.runs.size();
    for (const CastScratch::Run& r : s.other_runs) {
      std::vector<std::pair<double, double>> left{{r.t0, r.t1}};
      for (size_t i = 0; i < first; ++i) {
        const CastScratch::Run& q = s.runs[i];
        if (q.polygon != r.polygon) continue;
        std::vector<std::pair<double, double>> next;
        for (const auto& [a, b] : left) {
          if (q.t1 <= a || q.t0 >= b) {
            next.push_back({a, b});
            continue;
          }
          if (q.t0 > a) next.push_back({a, q.t0});
          if (q.t1 < b) next.push_back({q.t1, b});
        }
        left = std::move(next);
      }
      for (const auto& [a, b] : left)
        if (b - a > 1e-12) s.runs.push_back({r.polygon, r.x0, r.x1, a, b, r.pt0, r.pt1});
    }
  }
  const double tol = 1e-9 * scale_;
  for (const CastScratch::Run& r : s.runs) {
    EventSegment ev{r.polygon, point_on(w, r, r.t0), point_on(w, r, r.t1), r.t0, r.t1};
    if ((ev.b - ev.a).norm() > tol) {
      out.push_back(ev);
      ++counters.events;
    }
  }
}

namespace {
// 2-D frame of the wedge plane at its projection centre, and the wedge's ray family in it.
struct RayFamily {
  PlaneFrame fr;
  bool vgen;
  Vec2 A2, B2, L;
  explicit RayFamily(const Wedge& w)
      : fr(w.point_generator() ? w.gen_a : w.blk_a, w.normal), vgen(w.point_generator()) {
    A2 = fr.to2(vgen ? w.blk_a : w.gen_a), B2 = fr.to2(vgen ? w.blk_b : w.gen_b);
    L = B2 - A2;  // the parameter line (centre at the origin)
  }
  double ray_of(const Vec2& x) const { return cross2(A2, x) / cross2(x, L); }
  // Ray t in 2-D: origin and feature point.
  Vec2 origin(double t) const { return vgen ? Vec2(0, 0) : Vec2(A2 + t * L); }
  Vec2 feature(double t) const { return vgen ? Vec2(A2 + t * L) : Vec2(0, 0); }
};
}  // namespace

Vec3 WedgeCaster::point_on(const Wedge& w, const CastScratch::Run& p, double t) const {
  // A run ending where its piece ends (at the piece's own ray) ends at the piece's end point:
  // intersecting that ray with the piece again multiplies the rounding of the coordinates by
  // 1 / sin of a grazing angle, and far from the origin (a scene moved 1e4 of its sizes,
  // coordinates rounded to 1e-12 of it) a trace ending on a receiver's outline stopped 1.3e-9
  // of the receiver short of it (docs/ARCHITECTURE.md, robustness: invariance).
  if (t == p.pt0) return p.x0;
  if (t == p.pt1) return p.x1;
  const RayFamily rf(w);
  const Vec2 O = rf.origin(t), r = rf.feature(t) - O, y0 = rf.fr.to2(p.x0), dy = rf.fr.to2(p.x1) - y0;
  const double lam = cross2(y0 - O, dy) / cross2(r, dy);
  return rf.fr.to3(O + lam * r);
}

bool WedgeCaster::collect_pieces(const Wedge& w, int on_side, CastScratch& s) const {
  const RayFamily rf(w);
  const Vec2 &A2 = rf.A2, &B2 = rf.B2, &L = rf.L;
  const double tol = 1e-9 * scale_;
  s.pieces.clear();
  s.tested = 0;
  bool touched = false;
  std::vector<std::pair<Vec3, Vec3>>& cuts = s.cuts;
  for (PolygonId pid : s.candidates) {
    if (incident(w, pid)) continue;
    ++s.tested;
    cuts.clear();
    touched |= plane_cut(scene_, scene_.polygons[pid], w.normal, w.offset, tol, on_side, s, cuts);
    for (const auto& [x0, x1] : cuts) {
      // Clip to the cone(s) of rays at the projection centre (origin of the 2-D frame).
      const Vec2 y0 = rf.fr.to2(x0), y1 = rf.fr.to2(x1);
      auto keep = [&](Vec2 a, Vec2 b, double sgn) {
        // Cone between the rays from the centre through A2 and through B2 (sgn = +1 forward,
        // -1 the opposite cone).
        const double o = cross2(A2, B2) >= 0 ? 1.0 : -1.0;
        if (!clip_segment(a, b, Vec2(0, 0), sgn * A2, o)) return;
        if (!clip_segment(a, b, Vec2(0, 0), sgn * B2, -o)) return;
        if ((b - a).norm() <= tol) return;
        double ta = rf.ray_of(a), tb = rf.ray_of(b);
        // A cut ending at the blocker vertex (v resting on another object's edge: a chair leg
        // on its hub's side) runs along one ray, the ray of its other end; ray_of at the
        // centre is 0 / 0, and its rounding spread the cut as a contact over rays that pass
        // v freely. The object's other cuts still decide the rays it hides. (For an emitter
        // vertex x edge wedge the centre is the rays' origin: such a cut, spread or not, meets
        // the other rays at lambda ~ 0, which the visibility step does not count as a hit.)
        if (!rf.vgen) {
          if (a.norm() <= tol) ta = tb;
          if (b.norm() <= tol) tb = ta;
        }
        if (!std::isfinite(ta) || !std::isfinite(tb)) return;
        s.pieces.push_back({pid, rf.fr.to3(a), rf.fr.to3(b), ta, tb});
      };
      if (rf.vgen) {
        keep(y0, y1, 1.0);  // rays from s through e: one cone, the occluders before e included
      } else {
        // Rays from E through v: occluders between E and v (v's side of E's line), and the cone
        // beyond v.
        Vec2 a = y0, b = y1;
        const double side_v = cross2(L, Vec2(0, 0) - A2) >= 0 ? 1.0 : -1.0;
        if (clip_segment(a, b, A2, L, side_v)) keep(a, b, 1.0);
        keep(y0, y1, -1.0);
      }
    }
  }
  return touched;
}

// 3. 2-D visibility along the rays: on each elementary interval of t (between piece endpoints,
// where the depth order along the rays cannot change for non-interpenetrating input) the first
// piece hit decides: a hit before the feature occludes the event, a hit at the feature stops it
// (contact), and the first hit beyond is where the event is seen.
void WedgeCaster::visible_runs(const Wedge& w, CastScratch& s, std::vector<CastScratch::Run>& runs) const {
  const RayFamily rf(w);
  s.breaks.assign({0.0, 1.0});
  for (const auto& p : s.pieces)
    for (double t : {p.t0, p.t1})
      if (t > 0 && t < 1) s.breaks.push_back(t);
  std::sort(s.breaks.begin(), s.breaks.end());
  s.breaks.erase(std::unique(s.breaks.begin(), s.breaks.end()), s.breaks.end());
  const double leps = 1e-9;
  int current = -1;  // index of the piece receiving the open event run
  double run_t0 = 0;
  auto close_run = [&](double t_end) {
    if (current < 0) return;
    const auto& p = s.pieces[current];
    runs.push_back({p.polygon, p.x0, p.x1, run_t0, t_end, p.t0, p.t1});
    current = -1;
  };
  for (size_t k = 0; k + 1 < s.breaks.size(); ++k) {
    const double ta = s.breaks[k], tb = s.breaks[k + 1];
    if (tb - ta <= 1e-12) continue;
    const double tm = 0.5 * (ta + tb);
    const Vec2 O = rf.origin(tm), r = rf.feature(tm) - O;
    // Hits within the tie distance (1e-9 x the scene's size) of each other are at one point —
    // coplanar polygons of different objects, e.g. a box's bottom on the table it rests on —
    // and rounding must not pick between them: the ray meeting its polygon from behind (leaving
    // a solid, so what lies under it is covered) wins, then the lower polygon id.
    const double tie = 1e-9 * scale_ / r.norm();
    const Vec3 ray = r.x() * rf.fr.u + r.y() * rf.fr.v;
    auto preferred = [&](int i, int j) {  // at a tie, is piece i rather than piece j the hit?
      const PolygonId a = s.pieces[i].polygon, b = s.pieces[j].polygon;
      const bool ba = ray.dot(scene_.polygons[a].normal) > 0, bb = ray.dot(scene_.polygons[b].normal) > 0;
      return ba != bb ? ba : a < b;
    };
    int best = -1;
    double best_lam = INFINITY;
    for (size_t i = 0; i < s.pieces.size(); ++i) {
      const auto& p = s.pieces[i];
      if (std::min(p.t0, p.t1) > tm || std::max(p.t0, p.t1) < tm) continue;
      const Vec2 y0 = rf.fr.to2(p.x0), dy = rf.fr.to2(p.x1) - y0;
      const double den = cross2(r, dy);
      if (den == 0) continue;
      const double lam = cross2(y0 - O, dy) / den;
      if (!(lam > leps)) continue;
      if (best < 0 || lam < best_lam - tie || (lam <= best_lam + tie && preferred(int(i), best)))
        best_lam = std::min(lam, best_lam), best = int(i);
    }
    // The last feature along the ray: v (lambda = 1), or a non-emitter EV wedge's far edge.
    double far = 1;
    if (w.far_edge) {
      const Vec2 f0 = rf.fr.to2(w.far_a), df = rf.fr.to2(w.far_b) - f0;
      const double den = cross2(r, df);
      if (den != 0) far = std::max(1.0, cross2(f0 - O, df) / den);
    }
    int receiver = -1;
    if (best >= 0 && best_lam > far * (1 + leps)) receiver = best;  // else: occluded, at the feature, or nothing
    // Runs continue across breaks while the same piece stays the first hit.
    if (receiver != current) {
      close_run(ta);
      if (receiver >= 0) current = receiver, run_t0 = ta;
    }
  }
  close_run(1.0);
}

}  // namespace penumbra

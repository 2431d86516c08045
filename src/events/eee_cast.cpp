#include "events/eee_cast.h"

#include <algorithm>
#include <cmath>

#include "geometry/predicates.h"

namespace penumbra {
namespace {

// The direction of the ruling through the first edge's point at t, as a quadratic in t:
// dir(t) = (d2 x (q(t) - p2)) x (d3 x (q(t) - p3)), q(t) = p1 + t d1 (the line of the planes
// (q, L2) and (q, L3)); coefficients c[0] + c[1] t + c[2] t^2, in coordinates centred on the
// edges so they carry no offset.
struct RulingFamily {
  Vec3 origin, p1, d1;
  std::array<Vec3, 3> c;
  explicit RulingFamily(const EeeQuadric& q) {
    const auto& e = q.edges();
    origin = Vec3::Zero();
    for (const Segment3& s : e) origin += s.a + s.b;
    origin /= 6.0;
    p1 = e[0].a - origin, d1 = e[0].b - e[0].a;
    const Vec3 d2 = e[1].b - e[1].a, d3 = e[2].b - e[2].a;
    const Vec3 A = d2.cross(p1 - (e[1].a - origin)), B = d2.cross(d1);
    const Vec3 C = d3.cross(p1 - (e[2].a - origin)), D = d3.cross(d1);
    c = {A.cross(C), A.cross(D) + B.cross(C), B.cross(D)};
  }
  Vec3 point(double t) const { return origin + p1 + t * d1; }
  Vec3 dir(double t) const { return c[0] + t * (c[1] + t * c[2]); }
  // Coefficients of n.dir(t).
  std::array<double, 3> dot(const Vec3& n) const { return {n.dot(c[0]), n.dot(c[1]), n.dot(c[2])}; }
};

// At most two roots, without allocating (boundary_breaks runs per edge of every candidate).
struct TwoRoots {
  std::array<double, 2> v{};
  size_t n = 0;
  void push_back(double t) { v[n++] = t; }
  const double* begin() const { return v.data(); }
  const double* end() const { return v.data() + n; }
};

// Real roots of c0 + c1 t + c2 t^2 in (lo, hi), appended.
template <class Out>
void roots_in(double c0, double c1, double c2, double lo, double hi, Out& out) {
  const double scale = std::max({std::abs(c0), std::abs(c1), std::abs(c2)});
  if (scale == 0) return;
  auto add = [&](double t) {
    if (t > lo && t < hi) out.push_back(t);
  };
  if (std::abs(c2) <= 1e-13 * scale) {
    if (std::abs(c1) > 1e-13 * scale) add(-c0 / c1);
    return;
  }
  const double disc = c1 * c1 - 4 * c2 * c0;
  if (disc < 0) return;
  const double q = -0.5 * (c1 + std::copysign(std::sqrt(disc), c1));
  add(q / c2);
  if (q != 0) add(c0 / q);
}

// Crossing-number test of x (on the polygon's plane) against a polygon, in the plane's
// drop-axis projection; `poly` is the caller's buffer.
bool inside_polygon(const std::vector<Vec3>& pts, const Vec3& normal, const Vec3& x, std::vector<Vec2>& poly) {
  int ax = 0;
  for (int a = 1; a < 3; ++a)
    if (std::abs(normal[a]) > std::abs(normal[ax])) ax = a;
  const int i0 = (ax + 1) % 3, i1 = (ax + 2) % 3;
  poly.clear();
  for (const Vec3& p : pts) poly.emplace_back(p[i0], p[i1]);
  return point_in_polygon(poly, Vec2(x[i0], x[i1])) == PolygonSide::Inside;
}

// The t where the rulings cross the boundary of the polygon `pts`: where a boundary edge meets
// the quadric (a quadratic along the edge: Q is of degree 2), mapped to the first-edge parameter.
void boundary_breaks(const EeeQuadric& q, const std::vector<Vec3>& pts, double lo, double hi,
                     std::vector<double>& out) {
  for (size_t i = 0; i < pts.size(); ++i) {
    const Vec3 a = pts[i], b = pts[(i + 1) % pts.size()];
    const double f0 = q.eval(a), fh = q.eval(0.5 * (a + b)), f1 = q.eval(b);
    const double mag = q.magnitude(a) + q.magnitude(0.5 * (a + b)) + q.magnitude(b);
    if (std::max({std::abs(f0), std::abs(fh), std::abs(f1)}) <= 1e-12 * mag) continue;  // an edge on the quadric
    const double c2 = 2 * (f1 - 2 * fh + f0), c1 = f1 - f0 - c2;
    TwoRoots us;
    roots_in(f0, c1, c2, -1e-12, 1 + 1e-12, us);
    for (double u : us)
      if (const auto t = q.first_edge_parameter(a + std::clamp(u, 0.0, 1.0) * (b - a)))
        if (*t > lo && *t < hi) out.push_back(*t);
  }
}

}  // namespace

EeeCaster::EeeCaster(const Scene& scene, const SceneAdjacency& adj, const VoxelGrid* grid)
    : scene_(scene), adj_(adj), grid_(grid) {
  box_ = scene.bounds();
  scale_ = std::max(1e-300, box_.extent());
  const Vec3 pad = Vec3::Constant(1e-6 * scale_);
  box_.lo -= pad, box_.hi += pad;
}

void EeeCaster::cast(const EeeSurface& S, EeeScratch& s, EeeCastCounters& counters, std::vector<EeeEvent>& out) const {
  ++counters.surfaces;
  const EeeQuadric& Q = S.quadric;
  const Emitter& em = scene_.emitters[S.generator.emitter];
  const RulingFamily R(Q);
  const double eps = 1e-9 * scale_;
  const auto& valid = Q.valid();
  if (valid.empty()) return;
  const double tlo = valid.front().lo, thi = valid.back().hi;
  auto height = [&](const Vec3& x) { return em.normal.dot(x) - em.offset; };
  const std::array<double, 3> ndir = R.dot(em.normal);

  // The ruling at t as (point q on the first edge, direction oriented away from the emitter);
  // false where it is (nearly) parallel to the emitter plane and cannot carry light.
  auto ruling_at = [&](double t, Vec3& q, Vec3& d) {
    q = R.point(t), d = R.dir(t);
    const double nd = em.normal.dot(d), dn = d.norm();
    if (!(dn > 0) || std::abs(nd) <= 1e-12 * dn) return false;
    if (nd < 0) d = -d;
    return true;
  };
  auto hit_plane = [&](const Vec3& q, const Vec3& d, const Vec3& n, double off, Vec3& x) {
    const double den = n.dot(d);
    if (std::abs(den) <= 1e-14 * d.norm()) return false;
    x = q + ((off - n.dot(q)) / den) * d;
    return true;
  };
  // The outer loop (the emitter's own vertices when it has no holes: no copy), then the holes.
  const std::vector<Vec3> outer_copy = em.hole_begin.empty() ? std::vector<Vec3>() : em.outer();
  const std::vector<Vec3>& em_pts = em.hole_begin.empty() ? em.vertices : outer_copy;
  std::vector<std::vector<Vec3>> em_holes;
  for (int l = 1; l < em.loops(); ++l) em_holes.push_back(em.loop(l));
  std::vector<Vec2> poly2;  // inside_polygon's buffer
  auto in_emitter = [&](const Vec3& x) {
    if (!inside_polygon(em_pts, em.normal, x, poly2)) return false;
    for (const auto& h : em_holes)
      if (inside_polygon(h, em.normal, x, poly2)) return false;
    return true;
  };

  // The conditions on a ruling that do not depend on the other polygons: valid, leaving the
  // emitter polygon, meeting each scene edge in front of the emitter as a silhouette. They
  // change only at the breaks listed below (step 3), so where no elementary interval of those
  // passes, the surface casts nothing and no polygon need be looked at.
  auto ruling_ok = [&](double t, Vec3& q, Vec3& d, Vec3& o, double& far) {
    if (!Q.is_valid(t) || !ruling_at(t, q, d)) return false;
    o = q - (height(q) / em.normal.dot(d)) * d;  // where the ruling leaves the emitter plane
    if (!S.emitter_edge() && !in_emitter(o)) return false;
    const auto r = Q.ruling(t);
    if (!r) return false;
    const std::array<Vec3, 3> on{r->on_e1, r->on_e2, r->on_e3};
    far = 0;
    for (int i = 0; i < 3; ++i) {
      if (S.edges[i] < 0) continue;
      const double h = height(on[i]);
      if (!(h > eps)) return false;  // an edge behind the emitter plane
      far = std::max(far, h);
      // The ruling grazes the object at the edge: its faces on opposite sides of the ruling.
      const auto& fs = scene_.edges[S.edges[i]].polygons;
      if (fs.size() == 2) {
        const Polygon &f0 = scene_.polygons[fs[0]], &f1 = scene_.polygons[fs[1]];
        if ((f0.normal.dot(o) - f0.offset > 0) == (f1.normal.dot(o) - f1.offset > 0)) return false;
      } else if (fs.size() > 2) {
        return false;
      }
    }
    return true;
  };
  std::vector<double> fixed_breaks;
  for (const ParamInterval& iv : valid) fixed_breaks.push_back(iv.lo), fixed_breaks.push_back(iv.hi);
  roots_in(ndir[0], ndir[1], ndir[2], tlo, thi, fixed_breaks);
  for (EdgeId e : S.edges)
    if (e >= 0)
      for (PolygonId f : scene_.edges[e].polygons) {
        const auto nd = R.dot(scene_.polygons[f].normal);
        roots_in(nd[0], nd[1], nd[2], tlo, thi, fixed_breaks);
      }
  if (!S.emitter_edge()) {
    boundary_breaks(Q, em_pts, tlo, thi, fixed_breaks);
    for (const auto& h : em_holes) boundary_breaks(Q, h, tlo, thi, fixed_breaks);
  }
  std::sort(fixed_breaks.begin(), fixed_breaks.end());
  // Where the rulings are events at all (`live`: the elementary intervals of the fixed breaks
  // whose middle ruling passes, merged). Only rulings there can make a receiver, so only the
  // polygons they meet can change a run of the sweep: a polygon met elsewhere only adds breaks
  // where the receiver is -1 on both sides. An edge reaching the emitter plane makes the height
  // condition change between fixed breaks: then every valid ruling is searched.
  std::vector<ParamInterval> live;
  {
    bool crossing = false;
    for (EdgeId e : S.edges)
      if (e >= 0)
        crossing |=
            !(height(scene_.vertices[scene_.edges[e].v0]) > eps && height(scene_.vertices[scene_.edges[e].v1]) > eps);
    Vec3 q, d, o;
    double far;
    bool open = false;
    for (size_t i = 0; i + 1 < fixed_breaks.size(); ++i) {
      const double a = fixed_breaks[i], b = fixed_breaks[i + 1];
      if (!(b - a > 1e-13)) continue;
      if (ruling_ok(0.5 * (a + b), q, d, o, far)) {
        if (open)
          live.back().hi = b;
        else
          live.push_back({a, b}), open = true;
      } else {
        open = false;
      }
    }
    if (live.empty()) return;
    if (crossing) live = valid;
  }

  // 1. Candidate polygons: the grid's polygons around the live rulings from the emitter to where
  // they leave the scene box, sampled along t in chunks (each chunk's box padded by its chord).
  s.candidates.clear();
  s.chunks.clear();
  struct Slab {
    Vec3 centre, normal;
    double half_width = 0;
  };
  std::vector<Slab> slabs;  // per chunk
  if (grid_) {
    if (s.stamp.size() != grid_->polygon_count()) s.stamp.assign(grid_->polygon_count(), 0), s.query = 0;
    bool first = true;
    for (const ParamInterval& iv : live) {
      // 16 chunks over each valid interval: a live interval in it gets chunks no longer.
      const ParamInterval* in = &valid.front();
      for (const ParamInterval& v : valid)
        if (v.lo <= iv.lo && iv.hi <= v.hi) in = &v;
      const int samples = std::clamp(int(std::ceil(16 * (iv.hi - iv.lo) / (in->hi - in->lo))), 1, 16);
      Vec3 prev_a, prev_b;
      bool have_prev = false;
      for (int i = 0; i <= samples; ++i) {
        double t = iv.lo + (iv.hi - iv.lo) * double(i) / samples;
        Vec3 q, d;
        // A live interval may end at a ruling parallel to the emitter plane: its chunk starts
        // just inside.
        if (!ruling_at(t, q, d) && (i == 0 || i == samples)) t += (i == 0 ? 1e-7 : -1e-7) * (iv.hi - iv.lo);
        if (!ruling_at(t, q, d)) {
          have_prev = false;
          continue;
        }
        const Vec3 a = q - (height(q) / em.normal.dot(d)) * d;  // on the emitter plane
        double mu = INFINITY;
        for (int ax = 0; ax < 3; ++ax)
          if (d[ax] != 0) mu = std::min(mu, ((d[ax] > 0 ? box_.hi[ax] : box_.lo[ax]) - a[ax]) / d[ax]);
        if (!(mu > 0) || !std::isfinite(mu)) {
          have_prev = false;
          continue;
        }
        const Vec3 b = a + mu * d;
        if (have_prev) {
          Bounds3 bx;
          for (const Vec3& p : {a, b, prev_a, prev_b}) bx.extend(p);
          const double pad = std::max((a - prev_a).norm(), (b - prev_b).norm()) + eps;
          bx.lo -= Vec3::Constant(pad), bx.hi += Vec3::Constant(pad);
          if (!first) --s.query;  // one stamp pass over all chunks: each polygon listed once
          grid_->polygons_in_box(bx, s.stamp, s.query, s.more);
          first = false;
          s.candidates.insert(s.candidates.end(), s.more.begin(), s.more.end());
          s.chunks.push_back(bx);
          // The chunk is a thin sliver between two rulings: the slab around the plane of its
          // mean ruling and mean step, as thick as its corners reach from it, padded alike.
          Slab sl;
          sl.centre = 0.25 * (a + b + prev_a + prev_b);
          sl.normal = ((b - a) + (prev_b - prev_a)).cross((a - prev_a) + (b - prev_b));
          const double nn = sl.normal.norm();
          if (nn > 0 && std::isfinite(nn)) {
            sl.normal /= nn;
            for (const Vec3& p : {a, b, prev_a, prev_b})
              sl.half_width = std::max(sl.half_width, std::abs(sl.normal.dot(p - sl.centre)));
            sl.half_width += pad;
          } else {
            sl.normal = Vec3::Zero();  // no plane: the box alone
          }
          slabs.push_back(sl);
        }
        prev_a = a, prev_b = b, have_prev = true;
      }
    }
    // The grid lists whole voxels: keep the polygons whose own box meets a chunk's box and that
    // reach into its slab (a polygon a ruling hits in front of the emitter is within them).
    auto meets_a_chunk = [&](PolygonId pid) {
      const Polygon& poly = scene_.polygons[pid];
      Bounds3 pb;
      for (VertexId v : poly.vertices) pb.extend(scene_.vertices[v]);
      for (size_t c = 0; c < s.chunks.size(); ++c) {
        const Bounds3& cb = s.chunks[c];
        if (!((pb.lo.array() <= cb.hi.array()).all() && (cb.lo.array() <= pb.hi.array()).all())) continue;
        const Slab& sl = slabs[c];
        double lo = INFINITY, hi = -INFINITY;
        for (VertexId v : poly.vertices) {
          const double h = sl.normal.dot(scene_.vertices[v] - sl.centre);
          lo = std::min(lo, h), hi = std::max(hi, h);
        }
        if (lo <= sl.half_width && hi >= -sl.half_width) return true;
      }
      return false;
    };
    s.candidates.erase(
        std::remove_if(s.candidates.begin(), s.candidates.end(), [&](PolygonId pid) { return !meets_a_chunk(pid); }),
        s.candidates.end());
    std::sort(s.candidates.begin(), s.candidates.end());
  } else {
    for (PolygonId p = 0; p < PolygonId(scene_.polygons.size()); ++p) s.candidates.push_back(p);
  }
  auto incident = [&](PolygonId p) {
    for (EdgeId e : S.edges)
      if (e >= 0)
        for (PolygonId f : scene_.edges[e].polygons)
          if (f == p) return true;
    return false;
  };

  // 2. The (t, d) curves: per polygon, the t-intervals on which the ruling hits it.
  s.pieces.clear();
  s.breaks.clear();
  std::vector<Vec3> pts;
  for (PolygonId pid : s.candidates) {
    if (incident(pid)) continue;
    const Polygon& p = scene_.polygons[pid];
    ++counters.polygons_tested;
    pts.clear();
    for (VertexId v : p.vertices) pts.push_back(scene_.vertices[v]);
    bool front = false;  // rulings light only what lies in front of the emitter
    for (const Vec3& x : pts) front |= height(x) > eps;
    if (!front) continue;
    s.local.assign({tlo, thi});
    boundary_breaks(Q, pts, tlo, thi, s.local);
    const auto nd = R.dot(p.normal);
    roots_in(nd[0], nd[1], nd[2], tlo, thi, s.local);
    std::sort(s.local.begin(), s.local.end());
    for (size_t i = 0; i + 1 < s.local.size(); ++i) {
      const double a = s.local[i], b = s.local[i + 1];
      if (!(b > a)) continue;
      Vec3 q, d, x;
      if (!ruling_at(0.5 * (a + b), q, d) || !hit_plane(q, d, p.normal, p.offset, x)) continue;
      if (!inside_polygon(pts, p.normal, x, poly2)) continue;
      if (!s.pieces.empty() && s.pieces.back().polygon == pid && s.pieces.back().t1 == a)
        s.pieces.back().t1 = b;
      else
        s.pieces.push_back({pid, a, b});
    }
  }
  counters.pieces += long(s.pieces.size());

  // 3. The sweep's breaks: piece ends, the valid region's ends, the rulings parallel to the
  // emitter plane or to a face at one of the three edges (silhouette changes), and for a
  // non-emitter surface the rulings through the emitter's boundary.
  for (const auto& p : s.pieces) s.breaks.push_back(p.t0), s.breaks.push_back(p.t1);
  s.breaks.insert(s.breaks.end(), fixed_breaks.begin(), fixed_breaks.end());
  std::sort(s.breaks.begin(), s.breaks.end());
  s.breaks.erase(std::unique(s.breaks.begin(), s.breaks.end()), s.breaks.end());

  auto hit_point = [&](PolygonId pid, double t, Vec3& x) {
    Vec3 q, d;
    const Polygon& p = scene_.polygons[pid];
    return ruling_at(t, q, d) && hit_plane(q, d, p.normal, p.offset, x);
  };
  // The receiver of ruling t: the first polygon hit beyond the farthest edge, or -1 (occluded,
  // outside the emitter, not grazing an edge, or nothing beyond).
  auto receiver_at = [&](double t) -> PolygonId {
    Vec3 q, d, o;
    double far;
    if (!ruling_ok(t, q, d, o, far)) return -1;
    PolygonId best = -1;
    double best_h = INFINITY;
    for (const auto& p : s.pieces) {
      if (p.t0 > t || p.t1 < t) continue;
      const Polygon& poly = scene_.polygons[p.polygon];
      Vec3 x;
      if (!hit_plane(q, d, poly.normal, poly.offset, x)) continue;
      const double h = height(x);
      if (h > eps && h < far - eps) return -1;  // occluded between the emitter and the edges
      if (h > far + eps && h < best_h) best_h = h, best = p.polygon;
    }
    return best;
  };

  // 4. Runs of one receiver over consecutive elementary intervals.
  PolygonId current = -1;
  double run_t0 = 0;
  auto close_run = [&](double t_end) {
    if (current < 0) return;
    EeeEvent ev;
    ev.receiver = current;
    ev.t0 = run_t0, ev.t1 = t_end;
    if (hit_point(current, run_t0, ev.a) && hit_point(current, t_end, ev.b) &&
        hit_point(current, 0.5 * (run_t0 + t_end), ev.mid) && (ev.b - ev.a).norm() > eps) {
      out.push_back(ev);
      ++counters.events;
    }
    current = -1;
  };
  for (size_t i = 0; i + 1 < s.breaks.size(); ++i) {
    const double ta = s.breaks[i], tb = s.breaks[i + 1];
    if (!(tb - ta > 1e-13)) continue;
    const PolygonId r = receiver_at(0.5 * (ta + tb));
    if (r != current) {
      close_run(ta);
      if (r >= 0) current = r, run_t0 = ta;
    }
  }
  if (!s.breaks.empty()) close_run(s.breaks.back());
}

}  // namespace penumbra

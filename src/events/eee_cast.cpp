#include "events/eee_cast.h"

#include <algorithm>
#include <cmath>
#include <optional>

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

// A polygon in the drop-axis projection of its plane, for crossing-number tests of points on
// that plane (projected once, tested at many points).
struct ProjectedPolygon {
  int i0 = 0, i1 = 1;
  std::vector<Vec2> poly;
  void assign(const std::vector<Vec3>& pts, const Vec3& normal) {
    int ax = 0;
    for (int a = 1; a < 3; ++a)
      if (std::abs(normal[a]) > std::abs(normal[ax])) ax = a;
    i0 = (ax + 1) % 3, i1 = (ax + 2) % 3;
    poly.clear();
    for (const Vec3& p : pts) poly.emplace_back(p[i0], p[i1]);
  }
  bool inside(const Vec3& x) const { return point_in_polygon(poly, Vec2(x[i0], x[i1])) == PolygonSide::Inside; }
};

// The quadric of the same three edges taken relative to `centre` (their centre), and that centre:
// a point constructed relative to it (a polygon edge's midpoint, its crossing with the quadric)
// is not rounded at the scene's own coordinates, which 1e4 sizes from the world's origin put it
// ~1e-12 of the scene off the quadric — and a ruling at a grazing angle to the polygon then met
// it 3e-9 of the receiver inside its outline, a curve ending short of the edge it ends on. The
// differences of points within a factor 2 of each other are exact (Sterbenz).
struct CentredQuadric {
  Vec3 centre = Vec3::Zero();
  std::optional<EeeQuadric> q;
  CentredQuadric(const EeeQuadric& Q, const Vec3& c) : centre(c) {
    const auto& e = Q.edges();
    q = EeeQuadric::of({e[0].a - c, e[0].b - c}, {e[1].a - c, e[1].b - c}, {e[2].a - c, e[2].b - c});
    if (!q) q = Q, centre = Vec3::Zero();  // the centred edges rounded to a degenerate triple
  }
};

// The t where the rulings cross the boundary of the polygon `pts`: where a boundary edge meets
// the quadric (a quadratic along the edge: Q is of degree 2), mapped to the first-edge parameter.
// `at` is the caller's buffer for Q and its magnitude at the vertices (each shared by two edges).
void boundary_breaks(const CentredQuadric& cq, const std::vector<Vec3>& pts, double lo, double hi,
                     std::vector<double>& out, std::vector<std::array<double, 2>>& at) {
  const EeeQuadric& q = *cq.q;
  at.clear();
  for (const Vec3& p : pts) at.push_back(q.eval_with_magnitude(p - cq.centre));
  for (size_t i = 0; i < pts.size(); ++i) {
    const size_t j = (i + 1) % pts.size();
    const Vec3 a = pts[i] - cq.centre, b = pts[j] - cq.centre;
    const auto h = q.eval_with_magnitude(0.5 * (a + b));
    const double f0 = at[i][0], fh = h[0], f1 = at[j][0];
    const double mag = at[i][1] + h[1] + at[j][1];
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
  polygon_box_.resize(scene.polygons.size());
  for (size_t p = 0; p < scene.polygons.size(); ++p)
    for (VertexId v : scene.polygons[p].vertices) polygon_box_[p].extend(scene.vertices[v]);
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
  // Where ruling t (direction d) meets polygon pid's plane, from the ruling's point and the
  // polygon's first vertex relative to the edges' centre: the point at the scene's coordinates,
  // and the polygon's offset n.v, carry their rounding (~1e-12 of the scene 1e4 sizes from the
  // origin), which a ruling at a grazing angle to the plane multiplies by 1/sin.
  auto hit_polygon = [&](double t, const Vec3& d, PolygonId pid, Vec3& x) {
    const Polygon& p = scene_.polygons[pid];
    const double den = p.normal.dot(d);
    if (std::abs(den) <= 1e-14 * d.norm()) return false;
    const Vec3 ql = R.p1 + t * R.d1, vl = scene_.vertices[p.vertices[0]] - R.origin;
    x = R.origin + (ql + (p.normal.dot(vl - ql) / den) * d);
    return true;
  };
  const CentredQuadric centred(Q, R.origin);
  // The outer loop (the emitter's own vertices when it has no holes: no copy), then the holes.
  const std::vector<Vec3> outer_copy = em.hole_begin.empty() ? std::vector<Vec3>() : em.outer();
  const std::vector<Vec3>& em_pts = em.hole_begin.empty() ? em.vertices : outer_copy;
  std::vector<std::vector<Vec3>> em_holes;
  for (int l = 1; l < em.loops(); ++l) em_holes.push_back(em.loop(l));
  ProjectedPolygon em_outer;
  std::vector<ProjectedPolygon> em_projected_holes(em_holes.size());
  em_outer.assign(em_pts, em.normal);
  for (size_t h = 0; h < em_holes.size(); ++h) em_projected_holes[h].assign(em_holes[h], em.normal);
  auto in_emitter = [&](const Vec3& x) {
    if (!em_outer.inside(x)) return false;
    for (const auto& h : em_projected_holes)
      if (h.inside(x)) return false;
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
    boundary_breaks(centred, em_pts, tlo, thi, fixed_breaks, s.at);
    for (const auto& h : em_holes) boundary_breaks(centred, h, tlo, thi, fixed_breaks, s.at);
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

  // 1. Candidate polygons: those near the live rulings from the emitter to where they leave the
  // scene box, sampled along t in chunks. A chunk is a long thin sliver between two rulings; the
  // rulings between them stay within its pad (the longer of its two chords) of the convex hull
  // of its four corners, so it is held by the region of its box (padded), the slab around the
  // plane of its mean ruling and step (as thick as its corners reach from it, padded) and the
  // prism over its corners' hull in that plane (padded): the grid's voxels meeting the region
  // give the polygons, kept if no face plane of the region has all their vertices outside.
  s.candidates.clear();
  if (grid_) {
    if (s.stamp.size() != grid_->polygon_count()) s.stamp.assign(grid_->polygon_count(), 0), s.query = 0;
    s.regions.clear();
    s.region_planes.clear();
    s.found_in.clear();
    auto chunk = [&](const Vec3& pa, const Vec3& pb, const Vec3& a, const Vec3& b) {
      const double pad = std::max((a - pa).norm(), (b - pb).norm()) + eps;
      Bounds3 bx;
      for (const Vec3& p : {a, b, pa, pb}) bx.extend(p);
      bx.lo -= Vec3::Constant(pad), bx.hi += Vec3::Constant(pad);
      auto& planes = s.planes;
      planes.clear();
      const Vec3 centre = 0.25 * (a + b + pa + pb);
      Vec3 n = ((b - a) + (pb - pa)).cross((a - pa) + (b - pb));
      const double nn = n.norm();
      if (nn > 0 && std::isfinite(nn)) {
        n /= nn;
        double half_width = 0;
        for (const Vec3& p : {a, b, pa, pb}) half_width = std::max(half_width, std::abs(n.dot(p - centre)));
        half_width += pad;
        planes.push_back({n, n.dot(centre) + half_width});
        planes.push_back({-n, -n.dot(centre) + half_width});
        // The prism: the corners' convex hull in the plane's (u, v) coordinates, each hull edge
        // a half-space whose normal lies in the plane.
        const Vec3 u = n.unitOrthogonal(), v = n.cross(u);
        std::array<Vec2, 4> q;
        int m = 0;
        for (const Vec3& p : {a, b, pb, pa}) q[size_t(m++)] = Vec2(u.dot(p - centre), v.dot(p - centre));
        std::sort(q.begin(), q.end(),
                  [](const Vec2& x, const Vec2& y) { return x.x() < y.x() || (x.x() == y.x() && x.y() < y.y()); });
        auto cross2 = [](const Vec2& o, const Vec2& x, const Vec2& y) {
          return (x.x() - o.x()) * (y.y() - o.y()) - (x.y() - o.y()) * (y.x() - o.x());
        };
        std::array<Vec2, 8> hull;  // Andrew's monotone chain, counter-clockwise
        int h = 0;
        for (int i = 0; i < 4; ++i) {
          while (h >= 2 && cross2(hull[size_t(h - 2)], hull[size_t(h - 1)], q[size_t(i)]) <= 0) --h;
          hull[size_t(h++)] = q[size_t(i)];
        }
        for (int i = 2, lower = h + 1; i >= 0; --i) {
          while (h >= lower && cross2(hull[size_t(h - 2)], hull[size_t(h - 1)], q[size_t(i)]) <= 0) --h;
          hull[size_t(h++)] = q[size_t(i)];
        }
        --h;  // the last point repeats the first
        if (h >= 3)
          for (int i = 0; i < h; ++i) {
            const Vec2 e = hull[size_t((i + 1) % h)] - hull[size_t(i)];
            const double len = e.norm();
            if (!(len > 0)) continue;
            const Vec2 out(e.y() / len, -e.x() / len);
            const Vec3 w = out.x() * u + out.y() * v;
            planes.push_back({w, w.dot(centre) + out.dot(hull[size_t(i)]) + pad});
          }
      }
      // One stamp pass over all chunks: each polygon listed once, each voxel read once.
      if (!s.regions.empty()) --s.query;
      grid_->polygons_in_region(bx, planes, eps, s.stamp, s.query, s.more, &s.cell_stamp);
      s.candidates.insert(s.candidates.end(), s.more.begin(), s.more.end());
      s.found_in.resize(s.candidates.size(), s.regions.size());
      s.regions.push_back({bx, s.region_planes.size(), planes.size()});
      s.region_planes.insert(s.region_planes.end(), planes.begin(), planes.end());
    };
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
        if (have_prev) chunk(prev_a, prev_b, a, b);
        prev_a = a, prev_b = b, have_prev = true;
      }
    }
    // The grid lists whole voxels: keep the polygons that meet a chunk's region, their box and
    // then their vertices not wholly outside one of its face planes — first the chunk whose
    // voxels listed the polygon (it usually holds it), then the others.
    auto meets_chunk = [&](PolygonId pid, const EeeScratch::Region& r) {
      const Bounds3& pbx = polygon_box_[size_t(pid)];
      for (int a = 0; a < 3; ++a)
        if (pbx.lo[a] > r.box.hi[a] || r.box.lo[a] > pbx.hi[a]) return false;
      const Vec3 pc = pbx.center(), ph = 0.5 * pbx.diagonal();
      const VoxelGrid::HalfSpace *h0 = s.region_planes.data() + r.first, *h1 = h0 + r.count;
      for (const VoxelGrid::HalfSpace* h = h0; h != h1; ++h)
        if (h->n.dot(pc) - h->n.cwiseAbs().dot(ph) > h->d + eps) return false;
      for (const VoxelGrid::HalfSpace* h = h0; h != h1; ++h) {
        bool outside = true;
        for (VertexId vid : scene_.polygons[pid].vertices)
          if (h->n.dot(scene_.vertices[vid]) <= h->d + eps) {
            outside = false;
            break;
          }
        if (outside) return false;
      }
      return true;
    };
    size_t kept = 0;
    for (size_t c = 0; c < s.candidates.size(); ++c) {
      const PolygonId pid = s.candidates[c];
      const size_t first = s.found_in[c];
      bool met = meets_chunk(pid, s.regions[first]);
      for (size_t r = 0; r < s.regions.size() && !met; ++r) met = r != first && meets_chunk(pid, s.regions[r]);
      if (met) s.candidates[kept++] = pid;
    }
    s.candidates.resize(kept);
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
  ProjectedPolygon projected;
  for (PolygonId pid : s.candidates) {
    if (incident(pid)) continue;
    const Polygon& p = scene_.polygons[pid];
    ++counters.polygons_tested;
    pts.clear();
    for (VertexId v : p.vertices) pts.push_back(scene_.vertices[v]);
    bool front = false;  // rulings light only what lies in front of the emitter
    for (const Vec3& x : pts) front |= height(x) > eps;
    if (!front) continue;
    projected.assign(pts, p.normal);
    s.local.assign({tlo, thi});
    boundary_breaks(centred, pts, tlo, thi, s.local, s.at);
    const auto nd = R.dot(p.normal);
    roots_in(nd[0], nd[1], nd[2], tlo, thi, s.local);
    std::sort(s.local.begin(), s.local.end());
    for (size_t i = 0; i + 1 < s.local.size(); ++i) {
      const double a = s.local[i], b = s.local[i + 1];
      if (!(b > a)) continue;
      Vec3 q, d, x;
      if (!ruling_at(0.5 * (a + b), q, d) || !hit_polygon(0.5 * (a + b), d, pid, x)) continue;
      if (!projected.inside(x)) continue;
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
    return ruling_at(t, q, d) && hit_polygon(t, d, pid, x);
  };
  // The receiver of ruling t: the first polygon hit beyond the farthest edge, or -1 (occluded,
  // outside the emitter, not grazing an edge, or nothing beyond).
  // Outside the live rulings no candidate was searched, so nothing is received there (the
  // conditions of ruling_ok do not change between the fixed breaks).
  auto in_live = [&](double t) {
    return std::any_of(live.begin(), live.end(), [t](const ParamInterval& v) { return t >= v.lo && t <= v.hi; });
  };
  // Hits within 1e-9 of the scene's size of each other along the ruling are at one point
  // (coplanar polygons of different objects, a chair's part on another's face) and rounding must
  // not pick between them: as for the EV wedges (wedge_cast), the ruling meeting its polygon from
  // behind wins, then the lower polygon id.
  auto receiver_at = [&](double t) -> PolygonId {
    Vec3 q, d, o;
    double far;
    if (!in_live(t) || !ruling_ok(t, q, d, o, far)) return -1;
    const double tie = eps * std::abs(em.normal.dot(d)) / d.norm();  // 1e-9 of the scene along d, in height
    auto preferred = [&](PolygonId a, PolygonId b) {
      const bool ba = d.dot(scene_.polygons[a].normal) > 0, bb = d.dot(scene_.polygons[b].normal) > 0;
      return ba != bb ? ba : a < b;
    };
    PolygonId best = -1;
    double best_h = INFINITY;
    for (const auto& p : s.pieces) {
      if (p.t0 > t || p.t1 < t) continue;
      Vec3 x;
      if (!hit_polygon(t, d, p.polygon, x)) continue;
      const double h = height(x);
      if (h > eps && h < far - eps) return -1;  // occluded between the emitter and the edges
      if (h > far + eps && (best < 0 || h < best_h - tie || (h <= best_h + tie && preferred(p.polygon, best))))
        best_h = std::min(h, best_h), best = p.polygon;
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

#include "events/receiver_horizon.h"

#include "events/discontinuity_mesh.h"
#include "events/wedge.h"

#include <algorithm>
#include <cmath>

namespace penumbra {
namespace {

class Horizon {
 public:
  Horizon(const Scene& scene, const SceneAdjacency& adj, const VoxelGrid* grid, EmitterId k, PolygonId f,
          const std::vector<ContactSegment>& contacts)
      : scene_(scene), grid_(grid), F_(scene.polygons[f]), em_(scene.emitters[k]), k_(k), f_(f) {
    tol_ = 1e-9 * std::max(1e-300, scene.bounds().extent());
    Vec3 receiving = F_.normal;
    receives_from(scene, f, k, tol_, &receiving);
    side_ = receiving.dot(F_.normal) >= 0 ? 1 : -1;
    chord_ends();
    if (ends_.empty()) return;
    for (VertexId v : F_.vertices) box_.extend(scene_.vertices[v]);
    plane_edges(adj, contacts);
  }

  void vertex_events(std::vector<HorizonSegment>& out) const {
    for (VertexId v : vertices_)
      for (const auto& [edge, vertex, q, touch] : ends_) {
        // At an emitter vertex the region's corner is that vertex, whatever edge names the horizon.
        if (edge < 0) continue;
        Generator g;
        g.type = SurfaceType::EmitterEdgeVertex;
        g.emitter = k_;
        g.ids = {edge, v, -1};
        away_from(q, on_plane(scene_.vertices[v]), g, -1, out);
      }
  }

  // An edge e piercing f's plane at r, off the patch: its projection e' crosses the horizon at
  // r', and r' passes the chord end q where P lies on the line from q through r, beyond r. The
  // three lines are E, the in-plane edge h naming the horizon at q and e' (E_eEE, NOTES §2).
  // At a chord end that is an emitter vertex V (f's plane through V: a light's edge lying in it, a
  // lamp base's side under the light's edge), e' crosses V itself: the emitter vertex x edge event
  // (V, e), Fig. 7, whose wedge meets f's plane in that one ray.
  void piercing_events(std::vector<HorizonSegment>& out) const {
    for (const auto& [edge, vertex, q, touch] : ends_) {
      Bounds3 b = box_;
      b.extend(q);
      const Piercings x = piercings(b);
      for (const auto& [e, r] : x.points) {
        if (!silhouette_along(e, q) || occluded(r, q, e, -1, x.cuts)) continue;
        // An edge ending on the plane parallel to E: the plane (E, r) holds e, and the emitter
        // EV wedge through e's other end, cast onto f along this line, is the event (a handle's
        // depth edge along a light edge, the desk scenes' drawer fronts).
        if (edge >= 0 && ends_on_plane(e) && parallel(e, em_.vertices[em_.next(edge)] - em_.vertices[edge])) continue;
        Generator g;
        g.emitter = k_;
        if (edge < 0) {
          g.type = SurfaceType::EmitterVertexEdge;
          g.ids = {vertex, e, -1};
          away_from(q, r, g, -1, out);
          continue;
        }
        g.type = SurfaceType::EeEE;
        g.ids = {edge, -1, e};
        away_from(q, r, g, 1, out);
      }
    }
  }

  // The crossings of those lines with each other on the chord. Where a vertex v of the in-plane
  // edges (the name of the horizon changes at v') and a piercing point r of edge e meet the
  // horizon at one point X inside the emitter, P lies on the line X v r, beyond both: the three
  // lines are a', b' (v's in-plane edges, collinear) and e', the scene vertex x edge event of
  // NOTES §2 (non-emitter EV, plane (v, e)); a name of the horizon moves past e'. Where two
  // piercing points r1, r2 do, e1', e2' and the horizon are concurrent: EEE with a line of f's
  // plane, the sliver between them flips. Neither passes a chord end, so neither is above.
  void crossing_events(std::vector<HorizonSegment>& out) const {
    Bounds3 b = box_;
    for (const auto& end : ends_) b.extend(end.q);
    const Piercings x = piercings(b);
    std::vector<std::pair<EdgeId, Vec3>> front;  // piercing points in front of the emitter
    for (const auto& pr : x.points)
      if (height(pr.second) > tol_) front.push_back(pr);
    auto meets_emitter = [&](const Vec3& u, const Vec3& w, Vec3& X) {
      const double hu = height(u), hw = height(w);
      if (std::abs(hu - hw) <= tol_) return false;  // the line runs along the horizon
      X = u + (w - u) * (hu / (hu - hw));
      return on_chord(X);
    };
    // With an emitter edge E in f's plane the horizon is E's line and E names it (the in-plane
    // edges coincide with the light's own boundary): no name moves, and the sliver between e1',
    // e2' and the horizon is bounded by E (E_eEE {E, e1, e2}, its quadric degenerate in f's plane).
    for (VertexId v : edge_in_plane_ >= 0 ? std::vector<VertexId>() : vertices_) {
      const Vec3& pv = scene_.vertices[v];
      for (const auto& [e, r] : front) {
        if (scene_.edges[e].v0 == v || scene_.edges[e].v1 == v) continue;
        Vec3 X;
        if (!meets_emitter(pv, r, X)) continue;
        const Vec3& far = (pv - X).norm() > (r - X).norm() ? pv : r;
        if (occluded(far, X, e, -1, x.cuts)) continue;
        Generator g;
        g.type = SurfaceType::NonEmitterEV;
        g.emitter = k_;
        g.ids = {v, e, -1};
        away_from(X, far, g, -1, out);
      }
    }
    for (size_t i = 0; i < front.size(); ++i)
      for (size_t j = i + 1; j < front.size(); ++j) {
        const auto& [e1, r1] = front[i];
        const auto& [e2, r2] = front[j];
        if (share_polygon(e1, e2)) continue;  // one polygon's cut: the face seen edge-on, cast as a wedge
        Vec3 X;
        if (!meets_emitter(r1, r2, X)) continue;
        const Vec3& far = (r1 - X).norm() > (r2 - X).norm() ? r1 : r2;
        if (occluded(far, X, e1, e2, x.cuts)) continue;
        Generator g;
        g.emitter = k_;
        if (edge_in_plane_ >= 0) {
          g.type = SurfaceType::EeEE;
          g.ids = {edge_in_plane_, std::min(e1, e2), std::max(e1, e2)};
          away_from(X, far, g, -1, out);
          continue;
        }
        g.type = SurfaceType::EEE;
        g.ids = {-1, e1, e2};
        away_from(X, far, g, 0, out);
      }
  }

 private:
  double dist(const Vec3& x) const { return F_.normal.dot(x) - F_.offset; }
  bool in_plane(const Vec3& x) const { return std::abs(dist(x)) <= tol_; }
  Vec3 on_plane(const Vec3& x) const { return x - F_.normal * dist(x); }
  double height(const Vec3& x) const { return em_.normal.dot(x) - em_.offset; }
  bool polygon_in_plane(PolygonId p) const {
    for (VertexId v : scene_.polygons[p].vertices)
      if (!in_plane(scene_.vertices[v])) return false;
    return true;
  }

  // A polygon crossing f's plane: the pieces of it in the plane (between sorted crossings of
  // its outline, as the wedge casting's plane cut).
  struct Cut {
    PolygonId polygon;
    Vec3 a, b;
  };
  // The edges of the polygons near box b piercing f's plane strictly between their ends, or
  // ending on it and leaving it on f's receiving side, with the point r where they do (in b), and
  // those polygons' cuts.
  struct Piercings {
    std::vector<std::pair<EdgeId, Vec3>> points;  // by edge id
    std::vector<Cut> cuts;
  };
  // The polygons near box b (every polygon without the grid).
  std::vector<PolygonId> polygons_in(const Bounds3& b) const {
    std::vector<PolygonId> polygons;
    if (grid_) {
      std::vector<uint32_t> stamp(grid_->polygon_count(), 0);
      uint32_t query = 0;
      grid_->polygons_in_box(b, stamp, query, polygons);
    } else {
      for (PolygonId p = 0; p < PolygonId(scene_.polygons.size()); ++p) polygons.push_back(p);
    }
    return polygons;
  }
  Piercings piercings(const Bounds3& b) const {
    Piercings x;
    std::vector<EdgeId> edges;
    for (PolygonId p : polygons_in(b)) {
      for (EdgeId e : scene_.polygons[p].edges) edges.push_back(e);
      cut(p, x.cuts);
    }
    std::sort(edges.begin(), edges.end());
    edges.erase(std::unique(edges.begin(), edges.end()), edges.end());
    for (EdgeId e : edges) {
      const Vec3 &a = scene_.vertices[scene_.edges[e].v0], &c = scene_.vertices[scene_.edges[e].v1];
      const double ha = dist(a), hc = dist(c);
      const bool a_on = std::abs(ha) <= tol_, c_on = std::abs(hc) <= tol_;
      Vec3 r;
      if (a_on != c_on) {
        // An edge ending on f's plane at a vertex of no horizon edge (a corner touching the
        // plane): e' ends on the horizon at r', which passes the chord end as an edge piercing the
        // plane there does, where e leaves the plane on f's receiving side (behind it, e' lies
        // beyond the horizon). At a vertex of the horizon edges the vertex event holds that line.
        const VertexId w = a_on ? scene_.edges[e].v0 : scene_.edges[e].v1;
        if ((a_on ? hc : ha) * side_ <= 0 || std::binary_search(vertices_.begin(), vertices_.end(), w)) continue;
        r = on_plane(a_on ? a : c);
      } else {
        if (a_on || (ha > 0) == (hc > 0)) continue;
        r = on_plane(a + (c - a) * (ha / (ha - hc)));
      }
      if (!(r.array() >= b.lo.array() - tol_).all() || !(r.array() <= b.hi.array() + tol_).all()) continue;
      x.points.push_back({e, r});
    }
    return x;
  }
  // Is X (on the horizon) inside the emitter: an odd number of chord ends before it along the
  // horizon (the ends of every loop, so holes and reflex corners count), or at one.
  bool on_chord(const Vec3& X) const {
    const Vec3 dir = F_.normal.cross(em_.normal);
    const double t = dir.dot(X);
    int before = 0;
    for (const auto& end : ends_) {
      if ((end.q - X).norm() <= tol_) return true;
      before += !end.touch && dir.dot(end.q) < t;
    }
    return before % 2 == 1;
  }
  // Is e on its object's outline seen from the points P of the event line through x (a point of
  // the line off e's line)? The plane through x and e holds that line (it passes through e's
  // point on f's plane), so it is the plane (P, e) for each of them: e' bounds the object's
  // projection only where that plane supports the object at e (NOTES §1).
  bool silhouette_along(EdgeId e, const Vec3& x) const {
    const Vec3 &a = scene_.vertices[scene_.edges[e].v0], &b = scene_.vertices[scene_.edges[e].v1];
    Vec3 n = (b - a).cross(x - a);
    if (n.norm() <= 1e-12 * (b - a).norm() * (x - a).norm()) return true;
    n.normalize();
    return plane_supports_edge(scene_, e, n, n.dot(a), 1e-9);
  }
  bool ends_on_plane(EdgeId e) const {
    return in_plane(scene_.vertices[scene_.edges[e].v0]) || in_plane(scene_.vertices[scene_.edges[e].v1]);
  }
  bool parallel(EdgeId e, const Vec3& d) const {
    const Vec3 de = scene_.vertices[scene_.edges[e].v1] - scene_.vertices[scene_.edges[e].v0];
    return de.cross(d).norm() <= 1e-9 * de.norm() * d.norm();
  }
  bool share_polygon(EdgeId a, EdgeId b) const {
    for (PolygonId p : scene_.edges[a].polygons) {
      const auto& at_b = scene_.edges[b].polygons;
      if (std::find(at_b.begin(), at_b.end(), p) != at_b.end()) return true;
    }
    return false;
  }
  void cut(PolygonId pid, std::vector<Cut>& out) const {
    const Polygon& p = scene_.polygons[pid];
    const size_t m = p.vertices.size();
    std::vector<double> h(m);
    bool pos = false, neg = false;
    for (size_t i = 0; i < m; ++i) {
      h[i] = dist(scene_.vertices[p.vertices[i]]);
      if (std::abs(h[i]) <= tol_) h[i] = 0;
      pos |= h[i] > 0, neg |= h[i] < 0;
    }
    if (!pos || !neg) return;
    const Vec3 dir = F_.normal.cross(p.normal);
    std::vector<std::pair<double, Vec3>> xs;
    for (size_t i = 0; i < m; ++i) {
      const size_t j = (i + 1) % m;
      if ((h[i] >= 0) == (h[j] >= 0)) continue;
      const Vec3 &a = scene_.vertices[p.vertices[i]], &b = scene_.vertices[p.vertices[j]];
      const Vec3 x = h[i] == 0 ? a : Vec3(a + (b - a) * (h[i] / (h[i] - h[j])));
      xs.push_back({dir.dot(x), on_plane(x)});
    }
    std::sort(xs.begin(), xs.end(), [](const auto& x, const auto& y) { return x.first < y.first; });
    for (size_t i = 0; i + 1 < xs.size(); i += 2) out.push_back({pid, xs[i].second, xs[i + 1].second});
  }

  // Does a polygon not at edge e (nor at e2, if >= 0) cross the segment r..q (in f's plane)
  // properly: then e' does not reach the horizon point q from the points beyond r, and there is
  // no event.
  bool occluded(const Vec3& r, const Vec3& q, EdgeId e, EdgeId e2, const std::vector<Cut>& cuts) const {
    auto at = [&](EdgeId x, PolygonId p) {
      const auto& ps = scene_.edges[x].polygons;
      return x >= 0 && std::find(ps.begin(), ps.end(), p) != ps.end();
    };
    const Vec3 d = q - r;
    const double eps = 1e-9;
    for (const Cut& c : cuts) {
      if (at(e, c.polygon) || (e2 >= 0 && at(e2, c.polygon))) continue;
      const Vec3 ab = c.b - c.a;
      const double den = d.cross(ab).dot(F_.normal);
      if (std::abs(den) <= 1e-15 * d.norm() * ab.norm()) continue;
      const double s = (c.a - r).cross(ab).dot(F_.normal) / den, t = (c.a - r).cross(d).dot(F_.normal) / den;
      if (s > eps && s < 1 - eps && t > eps && t < 1 - eps) return true;
    }
    return false;
  }

  // Where the emitter's outline (each of its loops: the outer one and the holes') crosses f's
  // plane strictly inside an edge, and the emitter vertices lying in the plane where the outline
  // crosses or touches it: f's plane is fixed, so a vertex in it (a light's edge in the plane of
  // a box's side) is no case of measure zero for f's points. A vertex where the outline crosses
  // the plane, or that ends an edge lying in it, is an end; one where the outline only touches
  // the plane is a chord of length zero (it does not change the parity of on_chord).
  void chord_ends() {
    const int m = int(em_.vertices.size());
    std::vector<double> ds(m);
    for (int i = 0; i < m; ++i) {
      ds[i] = dist(em_.vertices[i]);
      if (std::abs(ds[i]) <= tol_) ds[i] = 0;
    }
    for (int i = 0; i < m; ++i) {
      const int j = em_.next(i), h = em_.prev(i);
      if ((ds[i] > 0 && ds[j] < 0) || (ds[i] < 0 && ds[j] > 0))
        ends_.push_back(
            {i, -1, em_.vertices[i] + (em_.vertices[j] - em_.vertices[i]) * (ds[i] / (ds[i] - ds[j])), false});
      if (ds[i] != 0) continue;
      if (ds[j] == 0) edge_in_plane_ = i;
      if (ds[h] == 0 && ds[j] == 0) continue;  // a straight vertex inside an edge in the plane
      const bool touch = ds[h] != 0 && ds[j] != 0 && (ds[h] > 0) == (ds[j] > 0);
      ends_.push_back({-1, i, em_.vertices[i], touch});
    }
  }

  // The edges that can name the horizon: in f's plane, with a polygon beyond them that is not
  // (it covers the emitter behind the plane up to the horizon): those of f's patch (the polygons
  // joined to f through shared edges in its plane, a triangulated face, all skipped by the
  // explicit backprojection from P) and at its vertices, and those of objects resting on f.
  // Their end vertices in front of the emitter are where the name changes.
  void plane_edges(const SceneAdjacency& adj, const std::vector<ContactSegment>& contacts) {
    std::vector<PolygonId> patch{f_};
    for (size_t i = 0; i < patch.size(); ++i)
      for (EdgeId e : scene_.polygons[patch[i]].edges)
        for (PolygonId q : scene_.edges[e].polygons)
          if (std::find(patch.begin(), patch.end(), q) == patch.end() && polygon_in_plane(q)) patch.push_back(q);
    std::vector<EdgeId> edges;
    for (PolygonId p : patch)
      for (VertexId v : scene_.polygons[p].vertices)
        edges.insert(edges.end(), adj.vertex_edges[v].begin(), adj.vertex_edges[v].end());
    for (const ContactSegment& c : contacts)
      if (c.receiver == f_ && c.edge >= 0) edges.push_back(c.edge);
    std::sort(edges.begin(), edges.end());
    edges.erase(std::unique(edges.begin(), edges.end()), edges.end());
    for (EdgeId e : edges) {
      const Edge& ed = scene_.edges[e];
      if (!in_plane(scene_.vertices[ed.v0]) || !in_plane(scene_.vertices[ed.v1])) continue;
      bool beyond = false;
      for (PolygonId q : ed.polygons) beyond |= !polygon_in_plane(q);
      if (!beyond) continue;
      horizon_edges_.push_back(e);
      for (VertexId v : {ed.v0, ed.v1})
        if (height(scene_.vertices[v]) > tol_) vertices_.push_back(v);
    }
    std::sort(vertices_.begin(), vertices_.end());
    vertices_.erase(std::unique(vertices_.begin(), vertices_.end()), vertices_.end());
  }

  // The in-plane edge naming the horizon at q seen from x: of those the segment x..q crosses, the
  // smallest id (the explicit backprojection's priority among collinear sources); -1 if none.
  EdgeId naming_edge(const Vec3& x, const Vec3& q) const {
    const Vec3 d = q - x;
    for (EdgeId e : horizon_edges_) {  // sorted by id
      const Vec3 &a = scene_.vertices[scene_.edges[e].v0], &b = scene_.vertices[scene_.edges[e].v1];
      const Vec3 ab = b - a;
      const double den = d.cross(ab).dot(F_.normal);
      if (std::abs(den) <= 1e-15 * d.norm() * ab.norm()) continue;
      const double s = (a - x).cross(ab).dot(F_.normal) / den, t = (a - x).cross(d).dot(F_.normal) / den;
      if (s > 0 && s <= 1 && t >= 0 && t <= 1) return e;
    }
    return -1;
  }

  // The segments on f of the ray from x away from q; `name` >= 0: the generator's id slot to
  // fill with the edge naming the horizon at q (the scene-edge ids sorted: ids[1..2] of E_eEE,
  // ids[0..2] of EEE).
  void away_from(const Vec3& q, const Vec3& x, Generator g, int name, std::vector<HorizonSegment>& out) const {
    Vec3 d = x - q;
    d -= F_.normal * F_.normal.dot(d);
    if (d.norm() <= tol_) return;
    const double reach = 2 * box_.extent() + (x - box_.center()).norm();
    const Vec3 far = x + d.normalized() * reach;
    for (const auto& [t0, t1] : clip_segment_to_polygon(scene_, F_, x, far)) {
      HorizonSegment s;
      s.a = x + (far - x) * t0, s.b = x + (far - x) * t1;
      s.through = x, s.from = q;
      if ((s.b - s.a).norm() <= tol_) continue;
      s.generator = g;
      if (name >= 0) {
        const EdgeId h = naming_edge(0.5 * (s.a + s.b), q);
        if (h < 0 || std::find(g.ids.begin(), g.ids.end(), h) != g.ids.end()) continue;
        s.generator.ids[size_t(name)] = h;
        std::sort(s.generator.ids.begin() + (g.type == SurfaceType::EEE ? 0 : 1), s.generator.ids.end());
      }
      out.push_back(s);
    }
  }

  const Scene& scene_;
  const VoxelGrid* grid_;
  const Polygon& F_;
  const Emitter& em_;
  EmitterId k_;
  PolygonId f_;
  double tol_ = 0;
  double side_ = 1;  // +1 when f receives on the side its normal points to, -1 on the other
  Bounds3 box_;
  // A chord end: where emitter edge `edge` crosses f's plane, or an emitter vertex `vertex` lying
  // in it (edge -1).
  struct End {
    int edge = -1, vertex = -1;
    Vec3 q;
    bool touch = false;  // the outline only touches f's plane at the vertex: a chord of length zero
  };
  std::vector<End> ends_;
  int edge_in_plane_ = -1;             // an emitter edge lying in f's plane: the horizon is its line
  std::vector<EdgeId> horizon_edges_;  // sorted
  std::vector<VertexId> vertices_;     // sorted
};

}  // namespace

std::vector<HorizonSegment> receiver_horizon_events(const Scene& scene, const SceneAdjacency& adj,
                                                    const VoxelGrid* grid, EmitterId k, PolygonId f,
                                                    const std::vector<ContactSegment>& contacts) {
  std::vector<HorizonSegment> out;
  const Horizon h(scene, adj, grid, k, f, contacts);
  h.vertex_events(out);
  h.piercing_events(out);
  h.crossing_events(out);
  return out;
}

}  // namespace penumbra

#include "events/receiver_horizon.h"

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
    chord_ends();
    if (ends_.empty()) return;
    for (VertexId v : F_.vertices) box_.extend(scene_.vertices[v]);
    plane_edges(adj, contacts);
  }

  void vertex_events(std::vector<HorizonSegment>& out) const {
    for (VertexId v : vertices_)
      for (const auto& [edge, q] : ends_) {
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
  void piercing_events(std::vector<HorizonSegment>& out) const {
    std::vector<uint32_t> stamp;
    uint32_t query = 0;
    std::vector<PolygonId> polygons;
    std::vector<EdgeId> edges;
    std::vector<Cut> cuts;
    for (const auto& [edge, q] : ends_) {
      Bounds3 b = box_;
      b.extend(q);
      polygons.clear();
      if (grid_) {
        stamp.assign(grid_->polygon_count(), 0);
        grid_->polygons_in_box(b, stamp, query, polygons);
      } else {
        for (PolygonId p = 0; p < PolygonId(scene_.polygons.size()); ++p) polygons.push_back(p);
      }
      edges.clear();
      cuts.clear();
      for (PolygonId p : polygons) {
        for (EdgeId e : scene_.polygons[p].edges) edges.push_back(e);
        cut(p, cuts);
      }
      std::sort(edges.begin(), edges.end());
      edges.erase(std::unique(edges.begin(), edges.end()), edges.end());
      for (EdgeId e : edges) {
        const Vec3 &a = scene_.vertices[scene_.edges[e].v0], &c = scene_.vertices[scene_.edges[e].v1];
        const double ha = dist(a), hc = dist(c);
        if (std::abs(ha) <= tol_ || std::abs(hc) <= tol_ || (ha > 0) == (hc > 0)) continue;
        const Vec3 r = on_plane(a + (c - a) * (ha / (ha - hc)));
        if (!(r.array() >= b.lo.array() - tol_).all() || !(r.array() <= b.hi.array() + tol_).all()) continue;
        if (occluded(r, q, e, cuts)) continue;
        Generator g;
        g.type = SurfaceType::EeEE;
        g.emitter = k_;
        g.ids = {edge, -1, e};
        away_from(q, r, g, 1, out);
      }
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

  // Does a polygon not at edge e cross the segment r..q (in f's plane) properly: then e' does not
  // reach the chord end q from the points beyond r, and there is no event.
  bool occluded(const Vec3& r, const Vec3& q, EdgeId e, const std::vector<Cut>& cuts) const {
    const auto& at_e = scene_.edges[e].polygons;
    const Vec3 d = q - r;
    const double eps = 1e-9;
    for (const Cut& c : cuts) {
      if (std::find(at_e.begin(), at_e.end(), c.polygon) != at_e.end()) continue;
      const Vec3 ab = c.b - c.a;
      const double den = d.cross(ab).dot(F_.normal);
      if (std::abs(den) <= 1e-15 * d.norm() * ab.norm()) continue;
      const double s = (c.a - r).cross(ab).dot(F_.normal) / den, t = (c.a - r).cross(d).dot(F_.normal) / den;
      if (s > eps && s < 1 - eps && t > eps && t < 1 - eps) return true;
    }
    return false;
  }

  // Where the emitter's outline crosses f's plane strictly inside an edge (a crossing at an
  // emitter vertex is the emitter-vertex case of measure zero, left out).
  void chord_ends() {
    const int m = int(em_.vertices.size());
    std::vector<double> ds(m);
    for (int i = 0; i < m; ++i) {
      ds[i] = dist(em_.vertices[i]);
      if (std::abs(ds[i]) <= tol_) ds[i] = 0;
    }
    for (int i = 0; i < m; ++i) {
      const int j = (i + 1) % m;
      if (!((ds[i] > 0 && ds[j] < 0) || (ds[i] < 0 && ds[j] > 0))) continue;
      ends_.push_back({i, em_.vertices[i] + (em_.vertices[j] - em_.vertices[i]) * (ds[i] / (ds[i] - ds[j]))});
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
  // fill with the edge naming the horizon at q (sorted into ids[1..2]).
  void away_from(const Vec3& q, const Vec3& x, Generator g, int name, std::vector<HorizonSegment>& out) const {
    Vec3 d = x - q;
    d -= F_.normal * F_.normal.dot(d);
    if (d.norm() <= tol_) return;
    const double reach = 2 * box_.extent() + (x - box_.center()).norm();
    const Vec3 far = x + d.normalized() * reach;
    for (const auto& [t0, t1] : clip_segment_to_polygon(scene_, F_, x, far)) {
      HorizonSegment s;
      s.a = x + (far - x) * t0, s.b = x + (far - x) * t1;
      s.through = x;
      if ((s.b - s.a).norm() <= tol_) continue;
      s.generator = g;
      if (name >= 0) {
        const EdgeId h = naming_edge(0.5 * (s.a + s.b), q);
        if (h < 0 || h == g.ids[2]) continue;
        s.generator.ids = {g.ids[0], std::min(h, g.ids[2]), std::max(h, g.ids[2])};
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
  Bounds3 box_;
  std::vector<std::pair<int, Vec3>> ends_;  // (emitter edge, point)
  std::vector<EdgeId> horizon_edges_;       // sorted
  std::vector<VertexId> vertices_;          // sorted
};

}  // namespace

std::vector<HorizonSegment> receiver_horizon_events(const Scene& scene, const SceneAdjacency& adj,
                                                    const VoxelGrid* grid, EmitterId k, PolygonId f,
                                                    const std::vector<ContactSegment>& contacts) {
  std::vector<HorizonSegment> out;
  const Horizon h(scene, adj, grid, k, f, contacts);
  h.vertex_events(out);
  h.piercing_events(out);
  return out;
}

}  // namespace penumbra

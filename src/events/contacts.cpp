#include "events/contacts.h"

#include <algorithm>
#include <cmath>

#include "geometry/polygon.h"
#include "geometry/predicates.h"

namespace penumbra {
namespace {

bool inside(const std::vector<Vec2>& poly, const Vec2& q) { return point_in_polygon(poly, q) == PolygonSide::Inside; }

}  // namespace

std::vector<std::pair<double, double>> clip_segment_to_polygon(const Scene& scene, const Polygon& p, const Vec3& a3,
                                                               const Vec3& b3) {
  const DropAxisFrame fr(p.normal);
  std::vector<Vec2> poly;
  Bounds3 bb;
  for (VertexId v : p.vertices) poly.push_back(fr.to2(scene.vertices[v])), bb.extend(scene.vertices[v]);
  const double size = bb.extent();
  const Vec2 a = fr.to2(a3), d = fr.to2(b3) - a;
  std::vector<double> ts{0.0, 1.0};
  for (size_t i = 0; i < poly.size(); ++i) {
    const Vec2 &c = poly[i], e = poly[(i + 1) % poly.size()] - poly[i];
    const double den = cross2(d, e);
    if (den == 0) continue;  // parallel: its endpoints (polygon vertices) bound the pieces instead
    const double t = cross2(c - a, e) / den, s = cross2(c - a, d) / den;
    if (t > 0 && t < 1 && s >= 0 && s <= 1) ts.push_back(t);
  }
  // Polygon vertices on the segment split it too (collinear boundary runs).
  const double len2 = d.squaredNorm();
  for (const Vec2& c : poly) {
    const double t = (c - a).dot(d) / len2;
    if (t > 0 && t < 1 && std::abs(cross2(d, c - a)) <= 1e-12 * len2) ts.push_back(t);
  }
  std::sort(ts.begin(), ts.end());
  std::vector<std::pair<double, double>> out;
  for (size_t i = 0; i + 1 < ts.size(); ++i) {
    if (ts[i + 1] - ts[i] <= 1e-12) continue;
    const Vec2 mid = a + 0.5 * (ts[i] + ts[i + 1]) * d;
    // Points on the boundary count as inside: a contact along a receiver's outline is kept.
    bool in = inside(poly, mid);
    for (size_t k = 0; k < poly.size() && !in; ++k) {
      const Vec2 &c = poly[k], e = poly[(k + 1) % poly.size()] - c;
      const double u = (mid - c).dot(e) / e.squaredNorm();
      in = u >= 0 && u <= 1 && std::abs(cross2(e, mid - c)) <= 1e-9 * size * e.norm();
    }
    if (!in) continue;
    if (!out.empty() && out.back().second == ts[i])
      out.back().second = ts[i + 1];
    else
      out.push_back({ts[i], ts[i + 1]});
  }
  return out;
}

std::vector<std::pair<Vec3, Vec3>> plane_trace_on_polygon(const Scene& scene, PolygonId pid, const Vec3& n, double d,
                                                          double tol) {
  const Polygon& p = scene.polygons[pid];
  double lo = INFINITY, hi = -INFINITY;
  Vec3 centroid = Vec3::Zero();
  Bounds3 box;
  for (VertexId v : p.vertices) {
    const Vec3& x = scene.vertices[v];
    const double h = n.dot(x) - d;
    lo = std::min(lo, h), hi = std::max(hi, h);
    centroid += x;
    box.extend(x);
  }
  std::vector<std::pair<Vec3, Vec3>> out;
  if (!(lo < -tol && hi > tol)) return out;
  centroid /= double(p.vertices.size());
  const Vec3 u = p.normal.cross(n);
  if (!(u.squaredNorm() > 0)) return out;
  // The point of the line nearest the centroid: the centroid moved within p's plane along the
  // in-plane direction normal to the line until it reaches the cutting plane.
  const Vec3 w = u.cross(p.normal);  // in p's plane, perpendicular to the line
  const Vec3 x0 = centroid - ((n.dot(centroid) - d) / n.dot(w)) * w;
  const Vec3 dir = u.normalized() * (2 * box.extent());
  const Vec3 a = x0 - dir, b = x0 + dir;
  for (const auto& [t0, t1] : clip_segment_to_polygon(scene, p, a, b))
    out.push_back({a + t0 * (b - a), a + t1 * (b - a)});
  return out;
}

std::vector<ContactSegment> interpenetration_contacts(const Scene& scene,
                                                      const std::vector<std::pair<ObjectId, ObjectId>>& pairs,
                                                      double tol) {
  std::vector<ContactSegment> out;
  for (const auto& [oa, ob] : pairs)
    for (PolygonId p : scene.objects[oa].polygons)
      for (PolygonId q : scene.objects[ob].polygons) {
        const Polygon &P = scene.polygons[p], &Q = scene.polygons[q];
        const Vec3 u = P.normal.cross(Q.normal);
        if (!(u.squaredNorm() > 1e-18)) continue;
        // The line's pieces inside P and inside Q; the crossing is their overlap.
        const auto in_p = plane_trace_on_polygon(scene, p, Q.normal, Q.offset, tol);
        if (in_p.empty()) continue;
        const auto in_q = plane_trace_on_polygon(scene, q, P.normal, P.offset, tol);
        for (const auto& [a, b] : in_p)
          for (const auto& [c, d] : in_q) {
            const double ta = u.dot(a), tb = u.dot(b), tc = u.dot(c), td = u.dot(d);
            const double lo = std::max(std::min(ta, tb), std::min(tc, td)),
                         hi = std::min(std::max(ta, tb), std::max(tc, td));
            if (!(hi - lo > tol * u.norm())) continue;
            // Points of each polygon's own trace (so each lies on that polygon's plane).
            auto at = [&](const Vec3& x0, const Vec3& x1, double t) {
              const double t0 = u.dot(x0), t1 = u.dot(x1);
              return Vec3(x0 + (x1 - x0) * ((t - t0) / (t1 - t0)));
            };
            out.push_back({p, -2 - q, at(a, b, lo), at(a, b, hi)});
            out.push_back({q, -2 - p, at(c, d, lo), at(c, d, hi)});
          }
      }
  return out;
}

std::vector<ContactSegment> d0_contacts(const Scene& scene, const VoxelGrid& grid, double tol) {
  std::vector<ContactSegment> out;
  std::vector<uint32_t> stamp(grid.polygon_count(), 0);
  uint32_t query = 0;
  std::vector<PolygonId> near;
  for (EdgeId e = 0; e < EdgeId(scene.edges.size()); ++e) {
    const Edge& ed = scene.edges[e];
    const Vec3 a = scene.vertices[ed.v0], b = scene.vertices[ed.v1];
    Bounds3 box;
    box.extend(a), box.extend(b);
    box.lo -= Vec3::Constant(tol), box.hi += Vec3::Constant(tol);
    grid.polygons_in_box(box, stamp, query, near);
    for (PolygonId r : near) {
      const Polygon& p = scene.polygons[r];
      if (p.object == ed.object) continue;
      if (std::abs(p.normal.dot(a) - p.offset) > tol || std::abs(p.normal.dot(b) - p.offset) > tol) continue;
      // Project onto the plane so the inserted line lies exactly on the receiver.
      const Vec3 pa = a - (p.normal.dot(a) - p.offset) * p.normal, pb = b - (p.normal.dot(b) - p.offset) * p.normal;
      for (const auto& [t0, t1] : clip_segment_to_polygon(scene, p, pa, pb))
        out.push_back({r, e, pa + t0 * (pb - pa), pa + t1 * (pb - pa)});
    }
  }
  return out;
}

std::vector<char> vertices_resting_on_edges(const Scene& scene, const SceneAdjacency& adj, const VoxelGrid& grid,
                                            double tol) {
  const std::vector<std::vector<EdgeId>> under = edges_under_vertices(scene, adj, grid, tol);
  std::vector<char> out(scene.vertices.size(), 0);
  for (size_t v = 0; v < under.size(); ++v) out[v] = !under[v].empty();
  return out;
}

std::vector<std::vector<EdgeId>> edges_under_vertices(const Scene& scene, const SceneAdjacency& adj,
                                                      const VoxelGrid& grid, double tol) {
  std::vector<std::vector<EdgeId>> out(scene.vertices.size());
  std::vector<uint32_t> stamp(grid.polygon_count(), 0);
  uint32_t query = 0;
  std::vector<PolygonId> near;
  for (VertexId v = 0; v < VertexId(scene.vertices.size()); ++v) {
    if (adj.vertex_polygons[v].empty()) continue;
    const ObjectId own = scene.polygons[adj.vertex_polygons[v][0]].object;
    const Vec3& p = scene.vertices[v];
    Bounds3 box;
    box.extend(p - Vec3::Constant(tol)), box.extend(p + Vec3::Constant(tol));
    near.clear();
    grid.polygons_in_box(box, stamp, query, near);
    for (PolygonId q : near) {
      if (scene.polygons[q].object == own) continue;
      for (EdgeId e : scene.polygons[q].edges) {
        const Vec3 &a = scene.vertices[scene.edges[e].v0], &c = scene.vertices[scene.edges[e].v1];
        const Vec3 d = c - a;
        const double t = (p - a).dot(d) / std::max(d.squaredNorm(), 1e-300);
        if (!(t > 0 && t < 1) || (p - a).norm() <= tol || (p - c).norm() <= tol) continue;
        if ((a + t * d - p).norm() <= tol && std::find(out[v].begin(), out[v].end(), e) == out[v].end())
          out[v].push_back(e);
      }
    }
  }
  return out;
}

}  // namespace penumbra

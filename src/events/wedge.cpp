#include "events/wedge.h"

#include <cmath>

namespace penumbra {
namespace {

// Projection centre C and parameter line A + t (B - A) of the ray family (see Wedge::ray_of).
void projection_of(const Wedge& w, Vec3& C, Vec3& A, Vec3& B) {
  if (w.point_generator()) {
    C = w.gen_a, A = w.blk_a, B = w.blk_b;
  } else {
    C = w.blk_a, A = w.gen_a, B = w.gen_b;
  }
}

// Which side of the plane the polygon lies on locally at edge e: +1, -1, or 0 (in the plane).
int side_at_edge(const Scene& scene, PolygonId f, EdgeId e, const Vec3& n, double tol) {
  const Polygon& p = scene.polygons[f];
  const Edge& ed = scene.edges[e];
  for (size_t i = 0; i < p.edges.size(); ++i) {
    if (p.edges[i] != e) continue;
    const Vec3 a = scene.vertices[p.vertices[i]], b = scene.vertices[p.vertices[(i + 1) % p.vertices.size()]];
    // The interior of a CCW polygon is to the left of each directed edge: w = n_f x (b - a).
    const Vec3 w = p.normal.cross(b - a).normalized();
    const double s = n.dot(w);
    (void)ed;
    return s > tol ? 1 : (s < -tol ? -1 : 0);
  }
  return 0;
}

}  // namespace

double Wedge::ray_of(const Vec3& x) const {
  Vec3 C, A, B;
  projection_of(*this, C, A, B);
  const Vec3 d = x - C, e = B - A;
  const double den = d.cross(e).dot(normal);
  if (den == 0) return std::numeric_limits<double>::quiet_NaN();
  return (A - C).cross(d).dot(normal) / den;
}

double Wedge::lambda(double t, const Vec3& x) const {
  const Vec3 O = origin(t), F = feature(t);
  const Vec3 r = F - O;
  return (x - O).dot(r) / r.squaredNorm();
}

// Returns the side (+1/-1, 0 if all faces in the plane) or 2 when not supporting.
static int support_side_edge(const Scene& scene, EdgeId e, const Vec3& n, double tol) {
  int side = 0;
  for (PolygonId f : scene.edges[e].polygons) {
    const int s = side_at_edge(scene, f, e, n, tol);
    if (s == 0) continue;
    if (side != 0 && s != side) return 2;
    side = s;
  }
  return side;
}

static int support_side_vertex(const Scene& scene, const SceneAdjacency& adj, VertexId v, const Vec3& n, double tol) {
  const Vec3 pv = scene.vertices[v];
  int side = 0;
  for (EdgeId e : adj.vertex_edges[v]) {
    const Edge& ed = scene.edges[e];
    const Vec3 w = scene.vertices[ed.v0 == v ? ed.v1 : ed.v0] - pv;
    const double s = n.dot(w) / w.norm();
    const int sg = s > tol ? 1 : (s < -tol ? -1 : 0);
    if (sg == 0) continue;
    if (side != 0 && sg != side) return 2;
    side = sg;
  }
  for (PolygonId f : adj.vertex_polygons[v]) {
    const Polygon& p = scene.polygons[f];
    if (std::abs(std::abs(p.normal.dot(n)) - 1) <= tol) continue;  // the polygon's own plane
    const size_t m = p.vertices.size();
    for (size_t i = 0; i < m; ++i) {
      if (p.vertices[i] != v) continue;
      const Vec3 prev = scene.vertices[p.vertices[(i + m - 1) % m]], next = scene.vertices[p.vertices[(i + 1) % m]];
      if ((pv - prev).cross(next - pv).dot(p.normal) < 0) return 2;  // reflex corner straddles the plane
    }
  }
  return side;
}

// Is v on the outline of its object seen from x: a boundary edge at v, or an edge at v whose
// two polygons face x oppositely.
bool silhouette_vertex_from(const Scene& scene, const SceneAdjacency& adj, VertexId v, const Vec3& x) {
  for (EdgeId e : adj.vertex_edges[v]) {
    const auto& ps = scene.edges[e].polygons;
    if (ps.size() == 1) return true;
    if (ps.size() != 2) continue;
    const Polygon &p0 = scene.polygons[ps[0]], &p1 = scene.polygons[ps[1]];
    if ((p0.normal.dot(x) - p0.offset > 0) != (p1.normal.dot(x) - p1.offset > 0)) return true;
  }
  return false;
}

bool plane_supports_edge(const Scene& scene, EdgeId e, const Vec3& n, double, double tol) {
  return support_side_edge(scene, e, n, tol) != 2;
}

bool plane_supports_vertex(const Scene& scene, const SceneAdjacency& adj, VertexId v, const Vec3& n, double,
                           double tol) {
  return support_side_vertex(scene, adj, v, n, tol) != 2;
}

std::vector<Wedge> emitter_ev_wedges(const Scene& scene, const SceneAdjacency& adj, EmitterId k, int first_surface_id,
                                     WedgeCounts* counts, const std::vector<char>* resting) {
  constexpr double kTol = 1e-9;  // on unit-vector dot products: a face within ~1e-9 rad of the plane is in it
  const Emitter& em = scene.emitters[k];
  const int m = int(em.vertices.size());
  const double scale = std::max(1e-300, scene.bounds().extent());
  // Signed height above the emitter plane; the emitter lights only h > 0.
  auto height = [&](const Vec3& x) { return em.normal.dot(x) - em.offset; };
  const double front_eps = 1e-9 * scale;
  // Which side of plane (n, d) the emitter lies on: +1/-1, or 0 when the plane cuts it.
  auto emitter_side = [&](const Vec3& n, double d) {
    int side = 0;
    for (const Vec3& s : em.vertices) {
      const double h = n.dot(s) - d;
      const int sg = h > kTol * scale ? 1 : (h < -kTol * scale ? -1 : 0);
      if (sg == 0) continue;
      if (side != 0 && sg != side) return 0;
      side = sg;
    }
    return side;
  };
  std::vector<Wedge> out;
  WedgeCounts c;
  // Emitter vertex s x scene edge e.
  for (int i = 0; i < m; ++i) {
    const Vec3 s = em.vertices[i];
    for (EdgeId e = 0; e < EdgeId(scene.edges.size()); ++e) {
      ++c.candidates;
      Vec3 a = scene.vertices[scene.edges[e].v0], b = scene.vertices[scene.edges[e].v1];
      const double ha = height(a), hb = height(b);
      if (ha <= front_eps && hb <= front_eps) continue;
      // Keep the part of e in front of the emitter: rays from s through the rest light nothing.
      // It is cut at the emitter plane itself, so the extreme ray lies in that plane and the
      // event ends on the emitter plane's trace (a blocker hinged on the light, or crossing its
      // plane), where the mesh has that trace as an edge.
      if (ha < 0) a = a + (b - a) * (-ha / (hb - ha));
      if (hb < 0) b = b + (a - b) * (-hb / (ha - hb));
      Vec3 n = (a - s).cross(b - s);
      if (n.norm() <= 1e-12 * (a - s).norm() * (b - s).norm()) continue;  // s on e's line
      n.normalize();
      const double d = n.dot(s);
      const int blocker = support_side_edge(scene, e, n, kTol);
      if (blocker == 2) continue;
      Wedge w;
      w.generator.type = SurfaceType::EmitterVertexEdge;
      w.generator.emitter = k;
      w.generator.ids = {i, e, -1};
      w.generator.surface = first_surface_id + int(out.size());
      const int es = emitter_side(n, d);
      w.generator.maximal = es != 0 && blocker != 0 && es == -blocker;
      w.emitter_side = es;
      w.gen_a = w.gen_b = s;
      w.blk_a = a, w.blk_b = b;
      w.normal = n, w.offset = d;
      out.push_back(w);
      ++c.emitter_vertex_edge;
      c.maximal += w.generator.maximal;
    }
  }
  // Emitter edge E x scene vertex v.
  for (int i = 0; i < m; ++i) {
    const Vec3 a = em.vertices[i], b = em.vertices[em.next(i)];
    for (VertexId v = 0; v < VertexId(scene.vertices.size()); ++v) {
      if (adj.vertex_edges[v].empty() && adj.vertex_polygons[v].empty()) continue;
      ++c.candidates;
      const Vec3 pv = scene.vertices[v];
      if (height(pv) <= front_eps) continue;
      Vec3 n = (b - a).cross(pv - a);
      if (n.norm() <= 1e-12 * (b - a).norm() * (pv - a).norm()) continue;
      n.normalize();
      const double d = n.dot(a);
      const int blocker = support_side_vertex(scene, adj, v, n, kTol);
      // A plane that cuts the object at v is still an event while v is on the outline seen
      // from E: the projections a', b' of the two outline edges at v lie on opposite sides of
      // E's line, so E|a' becomes E|b' and the corner a'|b' enters the emitter (three lines E,
      // a', b' concurrent, NOTES §2; NOTES §1's support rule is too strict here — the verifier
      // found the missing faces). Seen from beyond v, v is on the outline exactly when it is
      // seen from E (central symmetry through v flips every face's facing, not the outline).
      // A vertex resting on another object's edge is a corner of the two objects' outline.
      if (blocker == 2 && !(resting && (*resting)[v]) &&
          !(silhouette_vertex_from(scene, adj, v, a) || silhouette_vertex_from(scene, adj, v, b) ||
            silhouette_vertex_from(scene, adj, v, 0.5 * (a + b))))
        continue;
      Wedge w;
      w.generator.type = SurfaceType::EmitterEdgeVertex;
      w.generator.emitter = k;
      w.generator.ids = {i, v, -1};
      w.generator.surface = first_surface_id + int(out.size());
      const int es = emitter_side(n, d);
      w.generator.maximal = blocker != 2 && es != 0 && blocker != 0 && es == -blocker;  // a cut plane never separates
      w.emitter_side = es;
      w.gen_a = a, w.gen_b = b;
      w.blk_a = w.blk_b = pv;
      w.normal = n, w.offset = d;
      out.push_back(w);
      ++c.emitter_edge_vertex;
      c.maximal += w.generator.maximal;
    }
  }
  if (counts) *counts = c;
  return out;
}

}  // namespace penumbra

#include "events/eee_surfaces.h"

#include <tbb/blocked_range.h>
#include <tbb/enumerable_thread_specific.h>
#include <tbb/parallel_for.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <optional>
#include <set>

#include "events/nonemitter_ev.h"

namespace penumbra {
namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

Segment3 segment_of(const Scene& scene, EdgeId e) {
  return {scene.vertices[scene.edges[e].v0], scene.vertices[scene.edges[e].v1]};
}
bool adjacent(const Scene& scene, EdgeId a, EdgeId b) {
  const Edge &x = scene.edges[a], &y = scene.edges[b];
  return x.v0 == y.v0 || x.v0 == y.v1 || x.v1 == y.v0 || x.v1 == y.v1;
}
bool parallel(const Scene& scene, EdgeId a, EdgeId b) {
  const Segment3 x = segment_of(scene, a), y = segment_of(scene, b);
  const Vec3 u = x.b - x.a, v = y.b - y.a;
  return u.cross(v).norm() <= 1e-9 * u.norm() * v.norm();
}

// Do the lines of edges a and b lie in one plane (parallel, or crossing), b not on a's line?
bool coplanar_edges(const Scene& scene, EdgeId a, EdgeId b, double eps) {
  const Segment3 x = segment_of(scene, a), y = segment_of(scene, b);
  const Vec3 u = x.b - x.a, v = y.b - y.a;
  const Vec3 c = u.cross(v);
  if (c.norm() <= 1e-9 * u.norm() * v.norm()) return u.cross(y.a - x.a).norm() > eps * u.norm();
  return std::abs((y.a - x.a).dot(c)) <= eps * c.norm();
}

// A shadow edge of emitter k: in front of the emitter, and a boundary edge or a convex edge
// whose two faces face some point of the (convex) emitter oppositely. The facing pattern of a
// face is linear over the emitter, so it suffices that the vertices' patterns differ or one of
// them is a silhouette pattern.
bool shadow_edge(const Scene& scene, EmitterId k, EdgeId e, double eps) {
  const Emitter& em = scene.emitters[k];
  const Edge& ed = scene.edges[e];
  const double ha = em.normal.dot(scene.vertices[ed.v0]) - em.offset,
               hb = em.normal.dot(scene.vertices[ed.v1]) - em.offset;
  if (ha <= eps && hb <= eps) return false;
  if (ed.polygons.size() == 1) return true;
  if (ed.polygons.size() != 2) return false;
  const Polygon &f0 = scene.polygons[ed.polygons[0]], &f1 = scene.polygons[ed.polygons[1]];
  // Convex: f1's vertices off the edge lie behind f0's plane (coplanar faces are no silhouette).
  double off = 0;
  for (VertexId v : f1.vertices)
    if (v != ed.v0 && v != ed.v1) {
      const double h = f0.normal.dot(scene.vertices[v]) - f0.offset;
      if (std::abs(h) > std::abs(off)) off = h;
    }
  if (!(off < -eps)) return false;
  // The two face planes cut the emitter plane in two lines through the point where e's line
  // meets it; vertices on opposite sectors (both faces seen from one, neither from another)
  // put emitter points in a silhouette sector between them.
  int pattern = -1;
  for (const Vec3& s : em.vertices) {
    const bool a = f0.normal.dot(s) - f0.offset > 0, b = f1.normal.dot(s) - f1.offset > 0;
    if (a != b || (pattern >= 0 && pattern != int(a))) return true;
    pattern = int(a);
  }
  return false;  // all vertices see both faces alike: so does every point of the convex emitter
}

// The planes of the convex hull of a few points (brute force over triples): n.x <= d inside.
std::vector<std::pair<Vec3, double>> hull_planes(const std::vector<Vec3>& pts, double tol) {
  std::vector<std::pair<Vec3, double>> out;
  const size_t n = pts.size();
  for (size_t i = 0; i < n; ++i)
    for (size_t j = i + 1; j < n; ++j)
      for (size_t l = j + 1; l < n; ++l) {
        Vec3 nn = (pts[j] - pts[i]).cross(pts[l] - pts[i]);
        const double len = nn.norm();
        if (!(len > 0)) continue;
        nn /= len;
        double d = nn.dot(pts[i]);
        bool pos = false, neg = false;
        for (const Vec3& p : pts) {
          const double h = nn.dot(p) - d;
          pos |= h > tol, neg |= h < -tol;
        }
        if (pos && neg) continue;
        if (pos) nn = -nn, d = -d;
        out.push_back({nn, d});
      }
  return out;
}

// The emitter polygon on its own plane, as the quadric tests take it.
struct EmitterPlane {
  ReceiverFrame frame;
  std::vector<Vec2> outline;
  EmitterPlane(const Emitter& em) : frame(ReceiverFrame::for_polygon(em.vertices, em.normal)) {
    for (const Vec3& v : em.outer()) outline.push_back(frame.to_2d(v));  // holes: conservative
  }
};

// Does the quadric certainly miss the emitter: every emitter vertex strictly on one side (Eq. 2)
// and no emitter edge crossing it?
bool emitter_on_one_side(const EeeQuadric& q, const Emitter& em) {
  int sign = 0;
  for (const Vec3& s : em.vertices) {
    const double v = q.eval(s), m = q.magnitude(s);
    if (std::abs(v) <= 1e-12 * m) return false;
    const int sg = v > 0 ? 1 : -1;
    if (sign != 0 && sg != sign) return false;
    sign = sg;
  }
  const size_t m = em.vertices.size();
  for (size_t i = 0; i < m; ++i) {
    const Vec3 a = em.vertices[i], b = em.vertices[size_t(em.next(int(i)))];
    const double f0 = q.eval(a), fh = q.eval(0.5 * (a + b)), f1 = q.eval(b);
    const double c2 = 2 * (f1 - 2 * fh + f0), c1 = f1 - f0 - c2;
    if (c2 == 0) continue;            // linear: no sign change between same-signed ends
    const double u = -c1 / (2 * c2);  // the extremum along the edge
    if (u > 0 && u < 1 && (f0 + u * (c1 + u * c2)) * f0 <= 0) return false;
  }
  return true;
}

}  // namespace

void accumulate(EeeCounts& a, const EeeCounts& b) {
  a.eeee_vertices += b.eeee_vertices, a.eeee_tagged_triples += b.eeee_tagged_triples,
      a.eeee_surfaces += b.eeee_surfaces;
  a.eeee_crossing_wedges += b.eeee_crossing_wedges;
  a.eeee_coplanar_pairs += b.eeee_coplanar_pairs, a.eeee_coplanar_wedges += b.eeee_coplanar_wedges;
  a.eeee_parallel_planes += b.eeee_parallel_planes, a.eeee_parallel_wedges += b.eeee_parallel_wedges;
  a.queue += b.queue, a.candidates += b.candidates, a.examined += b.examined;
  a.quadrics += b.quadrics, a.culled += b.culled, a.surfaces += b.surfaces;
  a.eeee_segments += b.eeee_segments, a.eee_segments += b.eee_segments, a.arcs += b.arcs, a.dropped += b.dropped;
  a.time_eeee_s += b.time_eeee_s, a.time_eee_identify_s += b.time_eee_identify_s;
  a.time_cast_s += b.time_cast_s, a.time_insert_s += b.time_insert_s;
  a.cast.surfaces += b.cast.surfaces, a.cast.polygons_tested += b.cast.polygons_tested;
  a.cast.pieces += b.cast.pieces, a.cast.events += b.cast.events;
}

std::vector<Wedge> eeee_crossing_wedges(const Scene& scene, EmitterId k, const std::vector<std::array<int, 3>>& triples,
                                        int first_surface_id) {
  const Emitter& em = scene.emitters[k];
  const double scale = std::max(1e-300, scene.bounds().extent());
  std::vector<Wedge> out;
  for (const auto& [E, e1, e2] : triples) {
    const Segment3 s1 = segment_of(scene, e1), s2 = segment_of(scene, e2);
    const Vec3 d1 = s1.b - s1.a, d2 = s2.b - s2.a, c = d1.cross(d2);
    const double cn = c.norm();
    if (cn <= 1e-9 * d1.norm() * d2.norm()) continue;                  // parallel
    if (std::abs((s2.a - s1.a).dot(c)) > 1e-9 * cn * scale) continue;  // skew (or not coplanar)
    // The crossing: s1.a + u d1 = s2.a + v d2, u, v strictly inside.
    const double u = (s2.a - s1.a).cross(d2).dot(c) / (cn * cn), v = (s2.a - s1.a).cross(d1).dot(c) / (cn * cn);
    if (!(u > 1e-9 && u < 1 - 1e-9 && v > 1e-9 && v < 1 - 1e-9)) continue;
    const Vec3 x = s1.a + u * d1;
    if (!(em.normal.dot(x) - em.offset > 1e-9 * scale)) continue;
    const Vec3 a = em.vertices[E], b = em.vertices[em.next(E)];
    Vec3 n = (b - a).cross(x - a);
    if (n.norm() <= 1e-12 * (b - a).norm() * (x - a).norm()) continue;
    n.normalize();
    Wedge w;
    w.generator.type = SurfaceType::EeEE;
    w.generator.emitter = k;
    w.generator.ids = {E, e1, e2};
    w.generator.surface = first_surface_id + int(out.size());
    w.gen_a = a, w.gen_b = b;
    w.blk_a = w.blk_b = x;
    w.normal = n, w.offset = n.dot(a);
    int side = 0;
    for (const Vec3& s : em.vertices) {
      const double h = n.dot(s) - w.offset;
      const int sg = h > 1e-9 * scale ? 1 : (h < -1e-9 * scale ? -1 : 0);
      if (sg != 0) side = (side == 0 || side == sg) ? sg : 2;
    }
    w.emitter_side = side == 2 ? 0 : side;
    out.push_back(w);
  }
  return out;
}

namespace {

// For each queued edge e of the traced volumes, `visit(e, examined, found)` gets the edges met
// in its volume that are not parallel to e — or, with `coplanar`, those coplanar with e (parallel,
// or whose lines cross): the degenerate pairs of eeee_coplanar_wedges — in parallel over e;
// `found` is the thread's list of triples to keep, returned sorted and each once.
struct VolumeCounts {
  long queue = 0, candidates = 0, examined = 0, quadrics = 0, culled = 0;
};
template <class Visit>
std::vector<std::array<int, 3>> visit_edge_volumes(const Scene& scene, const EeeEdgeVolumes& vols, VolumeCounts& vc,
                                                   Visit&& visit, bool coplanar = false) {
  const double eps = 1e-9 * std::max(1e-300, scene.bounds().extent());
  struct Local {
    std::vector<EdgeId> examined;
    std::vector<std::array<int, 3>> found;
    VolumeCounts c;
  };
  tbb::enumerable_thread_specific<Local> locals;
  tbb::parallel_for(tbb::blocked_range<size_t>(0, vols.queued.size(), 4), [&](const tbb::blocked_range<size_t>& r) {
    Local& L = locals.local();
    for (size_t i = r.begin(); i < r.end(); ++i) {
      const EdgeId e = vols.queued[i];
      L.examined.clear();
      for (EdgeId x : vols.met[i])
        if (coplanar ? coplanar_edges(scene, x, e, eps) : !parallel(scene, x, e)) L.examined.push_back(x);
      L.c.examined += long(L.examined.size());
      visit(e, L.examined, L.found, L.c);
    }
  });
  std::vector<std::array<int, 3>> keys;
  vc.queue += long(vols.queued.size()), vc.candidates += vols.candidates;
  for (Local& L : locals) {
    keys.insert(keys.end(), L.found.begin(), L.found.end());
    vc.examined += L.c.examined, vc.quadrics += L.c.quadrics, vc.culled += L.c.culled;
  }
  std::sort(keys.begin(), keys.end());
  keys.erase(std::unique(keys.begin(), keys.end()), keys.end());
  return keys;
}

// The wedges found per item (in parallel), concatenated in item order and numbered from
// `first_surface_id` in that order, so the surface ids do not depend on the schedule.
std::vector<Wedge> number_in_order(std::vector<std::vector<Wedge>>& found, int first_surface_id) {
  std::vector<Wedge> out;
  for (std::vector<Wedge>& f : found)
    for (Wedge& w : f) {
      w.generator.surface = first_surface_id + int(out.size());
      out.push_back(std::move(w));
    }
  return out;
}

}  // namespace

EeeEdgeVolumes trace_edge_volumes(const Scene& scene, const VoxelGrid* grid, EmitterId k, EeeCounts* counts) {
  const auto t0 = Clock::now();
  const Emitter& em = scene.emitters[k];
  const double eps = 1e-9 * std::max(1e-300, scene.bounds().extent());
  const size_t ne = scene.edges.size();
  std::vector<char> shadow(ne, 0);
  EeeEdgeVolumes vols;
  for (EdgeId e = 0; e < EdgeId(ne); ++e)
    if ((shadow[size_t(e)] = shadow_edge(scene, k, e, eps))) vols.queued.push_back(e);
  vols.met.resize(vols.queued.size());
  struct Local {
    std::vector<uint32_t> stamp;
    uint32_t query = 0;
    std::vector<PolygonId> polygons;
    std::vector<EdgeId> edges;
    long candidates = 0;
  };
  tbb::enumerable_thread_specific<Local> locals;
  tbb::parallel_for(tbb::blocked_range<size_t>(0, vols.queued.size(), 4), [&](const tbb::blocked_range<size_t>& r) {
    Local& L = locals.local();
    for (size_t i = r.begin(); i < r.end(); ++i) {
      const EdgeId e = vols.queued[i];
      std::vector<Vec3> pts = em.vertices;
      const Segment3 se = segment_of(scene, e);
      pts.push_back(se.a), pts.push_back(se.b);
      const auto planes = hull_planes(pts, eps);
      Bounds3 box;
      for (const Vec3& p : pts) box.extend(p);
      edges_of_polygons_in_box(scene, grid, box, L.stamp, L.query, L.polygons, L.edges);
      L.candidates += long(L.edges.size());
      for (EdgeId x : L.edges) {
        if (x == e || !shadow[size_t(x)] || adjacent(scene, x, e)) continue;
        const Segment3 sx = segment_of(scene, x);
        bool outside = false;
        for (const auto& [n, d] : planes)
          if (n.dot(sx.a) - d > eps && n.dot(sx.b) - d > eps) {
            outside = true;
            break;
          }
        if (!outside) vols.met[i].push_back(x);
      }
    }
  });
  for (const Local& L : locals) vols.candidates += L.candidates;
  if (counts) counts->time_eee_identify_s += since(t0);
  return vols;
}

std::vector<EeeSurface> eeee_surfaces(const Scene& scene, const VoxelGrid* grid, EmitterId k,
                                      const std::vector<Wedge>& wedges, const std::vector<const ReceiverMesh*>& meshes,
                                      int first_surface_id, EeeCounts* counts,
                                      std::vector<std::array<int, 3>>* crossing, const EeeEdgeVolumes* volumes) {
  const EeeEdgeVolumes traced = volumes ? EeeEdgeVolumes() : trace_edge_volumes(scene, grid, k, counts);
  const EeeEdgeVolumes& vols = volumes ? *volumes : traced;
  const auto t0 = Clock::now();
  const Emitter& em = scene.emitters[k];
  const int m = int(em.vertices.size());
  // The wedge of (emitter vertex, scene edge), by its feature ids.
  std::map<std::pair<int, EdgeId>, int> wedge_of;
  for (const Wedge& w : wedges)
    if (w.generator.type == SurfaceType::EmitterVertexEdge)
      wedge_of[{w.generator.ids[0], w.generator.ids[1]}] = w.generator.surface;
  auto ev_wedge = [&](int tag) -> const Wedge* {
    if (tag < 0 || tag >= int(wedges.size())) return nullptr;
    const Wedge& w = wedges[tag];
    return w.generator.surface == tag && w.generator.type == SurfaceType::EmitterVertexEdge ? &w : nullptr;
  };
  std::set<std::array<int, 3>> triples;  // (emitter edge, e1 < e2)
  long vertices = 0;
  for (const ReceiverMesh* mesh : meshes)
    for (int v = 0; v < mesh->num_vertices(); ++v) {
      const auto& tags = mesh->tags(VertexHandle(v));
      bool counted = false;
      for (size_t i = 0; i < tags.size(); ++i) {
        const Wedge* a = ev_wedge(tags[i]);
        if (!a) continue;
        for (size_t j = i + 1; j < tags.size(); ++j) {
          const Wedge* b = ev_wedge(tags[j]);
          if (!b || b->generator.ids[0] != a->generator.ids[0]) continue;
          const EdgeId e1 = std::min(a->generator.ids[1], b->generator.ids[1]),
                       e2 = std::max(a->generator.ids[1], b->generator.ids[1]);
          if (e1 == e2 || adjacent(scene, e1, e2) || parallel(scene, e1, e2)) continue;
          const int s = a->generator.ids[0];
          triples.insert({em.prev(s), e1, e2});  // s ends the edge before it (t = 1)
          triples.insert({s, e1, e2});           // and starts its own edge (t = 0)
          if (!counted) ++vertices, counted = true;
        }
      }
    }
  // The triples no tagged vertex shows (their EV lines do not meet on a receiver, or meet where
  // they are hidden): each is seen from the volume of its farther scene edge, which the
  // ruling from the emitter edge crosses at the nearer one.
  const size_t tagged = triples.size();
  VolumeCounts vc;
  const auto more = visit_edge_volumes(
      scene, vols, vc,
      [&](EdgeId e, const std::vector<EdgeId>& ex, std::vector<std::array<int, 3>>& found, VolumeCounts&) {
        for (EdgeId x : ex)
          for (int E = 0; E < m; ++E) {
            const std::array<int, 3> key{E, std::min(e, x), std::max(e, x)};
            const auto q = EeeQuadric::of({em.vertices[E], em.vertices[em.next(E)]}, segment_of(scene, key[1]),
                                          segment_of(scene, key[2]));
            if (!q || !q->valid().empty()) found.push_back(key);  // no quadric: maybe a coplanar crossing
          }
      });
  triples.insert(more.begin(), more.end());
  std::vector<EeeSurface> out;
  auto tag_pair = [&](int s, EdgeId e1, EdgeId e2) -> std::array<int, 2> {
    const auto a = wedge_of.find({s, e1}), b = wedge_of.find({s, e2});
    if (a == wedge_of.end() || b == wedge_of.end()) return {-1, -1};
    return {std::min(a->second, b->second), std::max(a->second, b->second)};
  };
  // The quadrics of the triples, in parallel (each depends on its triple alone).
  const std::vector<std::array<int, 3>> ordered(triples.begin(), triples.end());
  std::vector<std::optional<EeeQuadric>> quadrics(ordered.size());
  tbb::parallel_for(tbb::blocked_range<size_t>(0, ordered.size(), 16), [&](const tbb::blocked_range<size_t>& r) {
    for (size_t i = r.begin(); i < r.end(); ++i) {
      const auto& [E, e1, e2] = ordered[i];
      quadrics[i] =
          EeeQuadric::of({em.vertices[E], em.vertices[em.next(E)]}, segment_of(scene, e1), segment_of(scene, e2));
    }
  });
  for (size_t i = 0; i < ordered.size(); ++i) {
    const auto& [E, e1, e2] = ordered[i];
    std::optional<EeeQuadric>& q = quadrics[i];
    if (!q) {
      if (crossing) crossing->push_back({E, e1, e2});
      continue;
    }
    if (q->valid().empty()) continue;
    EeeSurface S{Generator{}, std::move(*q)};
    S.generator.type = SurfaceType::EeEE;
    S.generator.emitter = k;
    S.generator.ids = {E, e1, e2};
    S.generator.surface = first_surface_id + int(out.size());
    S.edges = {-1, e1, e2};
    S.end_tags = {tag_pair(E, e1, e2), tag_pair(em.next(E), e1, e2)};
    out.push_back(std::move(S));
  }
  if (counts) {
    counts->eeee_vertices += vertices;
    counts->eeee_tagged_triples += long(tagged);
    counts->eeee_surfaces += long(out.size());
    counts->time_eeee_s += since(t0);
  }
  return out;
}

std::vector<Wedge> eeee_coplanar_wedges(const Scene& scene, const SceneAdjacency& adj, const VoxelGrid* grid,
                                        EmitterId k, int first_surface_id, EeeCounts* counts,
                                        const EeeEdgeVolumes* volumes) {
  const EeeEdgeVolumes traced = volumes ? EeeEdgeVolumes() : trace_edge_volumes(scene, grid, k, counts);
  const EeeEdgeVolumes& vols = volumes ? *volumes : traced;
  const auto t0 = Clock::now();
  const Emitter& em = scene.emitters[k];
  const int m = int(em.vertices.size());
  const double scale = std::max(1e-300, scene.bounds().extent()), eps = 1e-9 * scale;
  auto height = [&](const Vec3& x) { return em.normal.dot(x) - em.offset; };
  VolumeCounts vc;
  const auto keys = visit_edge_volumes(
      scene, vols, vc,
      [&](EdgeId e, const std::vector<EdgeId>& ex, std::vector<std::array<int, 3>>& found, VolumeCounts&) {
        for (EdgeId x : ex) found.push_back({-1, std::min(e, x), std::max(e, x)});
      },
      /*coplanar=*/true);
  // Each pair is examined on its own (in parallel); the wedges found are numbered in the order
  // of the pairs, as one sequential pass would.
  std::vector<std::vector<Wedge>> found(keys.size());
  std::vector<char> paired(keys.size(), 0);  // the plane of the pair cuts the emitter
  const CoplanarPairFans pierced(scene, adj, grid, k);
  auto examine = [&](const std::array<int, 3>& key, std::vector<Wedge>& here) {
    const EdgeId e1 = key[1], e2 = key[2];
    Segment3 s1 = segment_of(scene, e1), s2 = segment_of(scene, e2);
    const Vec3 d1 = s1.b - s1.a, d2 = s2.b - s2.a;
    Vec3 n = d1.cross(d2);
    if (n.norm() <= 1e-9 * d1.norm() * d2.norm()) n = d1.cross(s2.a - s1.a);
    if (!(n.norm() > 0)) return false;
    n.normalize();
    const double d = n.dot(s1.a);
    // A polygon at either edge lying in the plane: a face seen edge-on, whose fans
    // (events/nonemitter_ev.h) already hold every ray through its edges.
    bool face_plane = false;
    for (EdgeId e : {e1, e2})
      for (PolygonId f : scene.edges[e].polygons)
        face_plane |= std::abs(std::abs(scene.polygons[f].normal.dot(n)) - 1) <= 1e-9;
    if (face_plane) return false;
    // The parts of the edges in front of the emitter.
    auto front = [&](Segment3& sg) {
      const double ha = height(sg.a), hb = height(sg.b);
      if (ha <= eps && hb <= eps) return false;
      if (ha < eps) sg.a = sg.a + (sg.b - sg.a) * ((eps - ha) / (hb - ha));
      if (hb < eps) sg.b = sg.b + (sg.a - sg.b) * ((eps - hb) / (ha - hb));
      return true;
    };
    if (!front(s1) || !front(s2)) return false;
    // Up the plane, away from the emitter: every point in front of the emitter is seen from a
    // point X of the emitter plane at an angle in (-pi/2, pi/2) from it.
    Vec3 up = em.normal - em.normal.dot(n) * n;
    if (up.norm() <= 1e-9) return false;  // the plane is the emitter's
    up.normalize();
    const Vec3 side = n.cross(up);
    std::vector<double> hs(m);
    bool pos = false, neg = false;
    for (int i = 0; i < m; ++i) {
      hs[i] = n.dot(em.vertices[i]) - d;
      if (std::abs(hs[i]) <= eps) hs[i] = 0;
      pos |= hs[i] >= 0, neg |= hs[i] < 0;
    }
    if (!pos || !neg) return false;  // the plane misses the emitter
    for (int i = 0; i < m; ++i) {
      const int j = em.next(i);
      if ((hs[i] >= 0) == (hs[j] >= 0)) continue;
      const Vec3 &a = em.vertices[i], &b = em.vertices[j];
      const Vec3 X = hs[i] == 0 ? a : (hs[j] == 0 ? b : Vec3(a + (b - a) * (hs[i] / (hs[i] - hs[j]))));
      auto to2 = [&](const Vec3& p) { return Vec2((p - X).dot(up), (p - X).dot(side)); };
      auto angle = [&](const Vec3& p) {
        const Vec2 q = to2(p);
        return std::atan2(q.y(), q.x());
      };
      // Where the ray from X at angle th meets the line of segment sg (lambda along the unit ray).
      auto hit = [&](const Segment3& sg, double th, double* lambda) {
        const Vec2 r(std::cos(th), std::sin(th)), q0 = to2(sg.a), dq = to2(sg.b) - q0;
        const double den = r.x() * dq.y() - r.y() * dq.x();
        *lambda = den == 0 ? INFINITY : (q0.x() * dq.y() - q0.y() * dq.x()) / den;
        return Vec3(X + *lambda * (std::cos(th) * up + std::sin(th) * side));
      };
      const Vec2 p1a = to2(s1.a), p1b = to2(s1.b), p2a = to2(s2.a), p2b = to2(s2.b);
      auto on_line = [](const Vec2& p, const Vec2& q) {
        return std::abs(p.x() * q.y() - p.y() * q.x()) <= 1e-12 * p.norm() * q.norm();
      };
      if (on_line(p1a, p1b) || on_line(p2a, p2b)) continue;  // X on an edge's line
      const double a1 = angle(s1.a), b1 = angle(s1.b), a2 = angle(s2.a), b2 = angle(s2.b);
      const double lo = std::max(std::min(a1, b1), std::min(a2, b2)), hi = std::min(std::max(a1, b1), std::max(a2, b2));
      if (!(hi - lo > 1e-12)) continue;  // no ray from X meets both
      // The rays in [lo, hi] meet both edges; where the edges' lines cross, their order along
      // the rays swaps.
      std::vector<double> cuts{lo, hi};
      const Vec3 c = d1.cross(d2);
      if (c.norm() > 1e-9 * d1.norm() * d2.norm()) {
        const double u = (s2.a - s1.a).cross(d2).dot(c) / c.squaredNorm();
        const Vec3 z = s1.a + u * d1;
        if (height(z) > eps) {
          const double tz = angle(z);
          if (tz > lo && tz < hi) cuts.insert(cuts.begin() + 1, tz);
        }
      }
      for (size_t q = 0; q + 1 < cuts.size(); ++q) {
        const double ta = cuts[q], tb = cuts[q + 1], tm = 0.5 * (ta + tb);
        double l1, l2, la, lb;
        hit(s1, tm, &l1), hit(s2, tm, &l2);
        const Segment3& nearer = l1 <= l2 ? s1 : s2;
        const Segment3& farther = l1 <= l2 ? s2 : s1;
        Wedge w;
        w.generator.type = SurfaceType::EeEE;
        w.generator.emitter = k;
        w.generator.ids = {i, e1, e2};
        w.from_point = true;
        w.gen_a = w.gen_b = X;
        w.blk_a = hit(nearer, ta, &la), w.blk_b = hit(nearer, tb, &lb);
        if (!w.blk_a.allFinite() || !w.blk_b.allFinite() || (w.blk_b - w.blk_a).norm() <= 1e-12 * scale) continue;
        w.far_edge = true;
        w.far_a = hit(farther, ta, &la), w.far_b = hit(farther, tb, &lb);
        w.normal = n, w.offset = d;
        w.emitter_side = 0;
        here.push_back(w);
      }
    }
    // The strip between e1' and e2' ends where an edge piercing the plane crosses it.
    pierced.fans(e1, e2, n, d, here);
    return true;
  };
  tbb::parallel_for(tbb::blocked_range<size_t>(0, keys.size(), 8), [&](const tbb::blocked_range<size_t>& r) {
    for (size_t i = r.begin(); i < r.end(); ++i) paired[i] = examine(keys[i], found[i]);
  });
  long pairs = 0;
  for (char x : paired) pairs += x;
  std::vector<Wedge> out = number_in_order(found, first_surface_id);
  (void)adj;
  if (counts) {
    counts->eeee_coplanar_pairs += pairs;
    counts->eeee_coplanar_wedges += long(out.size());
    counts->time_eeee_s += since(t0);
  }
  return out;
}

std::vector<Wedge> eeee_parallel_wedges(const Scene& scene, const VoxelGrid* grid, EmitterId k,
                                        const std::vector<Wedge>& wedges, int first_surface_id, EeeCounts* counts) {
  const auto t0 = Clock::now();
  const Emitter& em = scene.emitters[k];
  const double scale = std::max(1e-300, scene.bounds().extent()), eps = 1e-9 * scale;
  auto height = [&](const Vec3& x) { return em.normal.dot(x) - em.offset; };
  std::vector<char> shadow(scene.edges.size(), 0);
  for (EdgeId e = 0; e < EdgeId(scene.edges.size()); ++e) shadow[e] = shadow_edge(scene, k, e, eps);
  // Each wedge's plane is examined on its own (in parallel); the wedges found are numbered in
  // the order of the wedges, as one sequential pass would.
  struct Local {
    std::vector<uint32_t> stamp;
    uint32_t query = 0;
    std::vector<PolygonId> polygons;
    std::vector<EdgeId> edges;
  };
  tbb::enumerable_thread_specific<Local> locals;
  std::vector<std::vector<Wedge>> found(wedges.size());
  std::vector<char> plane(wedges.size(), 0);
  auto examine = [&](const Wedge& w, Local& L, std::vector<Wedge>& here) {
    // The wedge (s, e) whose plane holds the emitter edge E starting at s: E parallel to e.
    if (w.generator.type != SurfaceType::EmitterVertexEdge) return false;
    const int E = w.generator.ids[0];
    const EdgeId e = w.generator.ids[1];
    const Vec3 ea = em.vertices[E], eb = em.vertices[em.next(E)];
    const Vec3 de = eb - ea, db = w.blk_b - w.blk_a;
    if (de.cross(db).norm() > 1e-9 * de.norm() * db.norm() || std::abs(w.normal.dot(eb) - w.offset) > eps) return false;
    // The lines from E through e sweep the strip between them and, beyond e, a fan to the
    // scene's bounds: the polygons near it.
    Bounds3 box;
    for (const Vec3& x : {ea, eb, w.blk_a, w.blk_b}) box.extend(x);
    for (const Vec3& g : {ea, eb})
      for (const Vec3& b : {w.blk_a, w.blk_b}) box.extend(b + (b - g).normalized() * (4 * scale));
    edges_of_polygons_in_box(scene, grid, box, L.stamp, L.query, L.polygons, L.edges);
    // The rays from E(t) through a point y meet e's segment for t between the lines from y
    // through e's ends (E's line parametrized by t, 0 at ea, 1 at eb).
    auto t_on_E = [&](const Vec3& y, const Vec3& q) {
      const Vec3 r = q - y, n = w.normal;
      const double den = de.cross(r).dot(n);
      // y on e's line (x crosses e's line outside e, two coplanar edges of the furniture): no line
      // through y but e's own meets e, so there is no wedge. The sine of r's angle with E is 0
      // exactly only on axis-aligned input; rotated, its rounding (1e-17) put t at 1e16 and made a
      // wedge over all of E (2desks rotated 0.5 rad: EeEE (E2, e602, e376) and six more).
      return std::abs(den) <= 1e-9 * de.norm() * r.norm() ? std::numeric_limits<double>::quiet_NaN()
                                                          : (y - ea).cross(r).dot(n) / den;
    };
    for (EdgeId x : L.edges) {
      if (x == e || !shadow[x]) continue;
      const Vec3 xa = scene.vertices[scene.edges[x].v0], xb = scene.vertices[scene.edges[x].v1];
      const double ha = w.normal.dot(xa) - w.offset, hb = w.normal.dot(xb) - w.offset;
      if (!((ha > eps && hb < -eps) || (ha < -eps && hb > eps))) continue;  // does not cross the plane
      const Vec3 y = xa + (xb - xa) * (ha / (ha - hb));
      if (!(height(y) > eps)) continue;
      const double ta = t_on_E(y, w.blk_a), tb = t_on_E(y, w.blk_b);
      if (!std::isfinite(ta) || !std::isfinite(tb)) continue;
      const double lo = std::max(0.0, std::min(ta, tb)), hi = std::min(1.0, std::max(ta, tb));
      if (!(hi - lo > 1e-9)) continue;
      Wedge j;
      j.generator.type = SurfaceType::EeEE;
      j.generator.emitter = k;
      j.generator.ids = {E, e, x};
      j.gen_a = ea + lo * de, j.gen_b = ea + hi * de;
      j.blk_a = j.blk_b = y;
      j.far_edge = true;
      j.far_a = w.blk_a, j.far_b = w.blk_b;
      j.normal = w.normal, j.offset = w.offset;
      j.emitter_side = w.emitter_side;
      here.push_back(j);
    }
    return true;
  };
  tbb::parallel_for(tbb::blocked_range<size_t>(0, wedges.size(), 8), [&](const tbb::blocked_range<size_t>& r) {
    Local& L = locals.local();
    for (size_t i = r.begin(); i < r.end(); ++i) plane[i] = examine(wedges[i], L, found[i]);
  });
  long planes = 0;
  for (char x : plane) planes += x;
  std::vector<Wedge> out = number_in_order(found, first_surface_id);
  if (counts) {
    counts->eeee_parallel_planes += planes;
    counts->eeee_parallel_wedges += long(out.size());
    counts->time_eeee_s += since(t0);
  }
  return out;
}

std::vector<EeeSurface> nonemitter_eee_surfaces(const Scene& scene, const SceneAdjacency& adj, const VoxelGrid* grid,
                                                EmitterId k, int first_surface_id, EeeCounts* counts,
                                                const EeeEdgeVolumes* volumes) {
  (void)adj;
  const EeeEdgeVolumes traced = volumes ? EeeEdgeVolumes() : trace_edge_volumes(scene, grid, k, counts);
  const EeeEdgeVolumes& vols = volumes ? *volumes : traced;
  const auto t0 = Clock::now();
  const Emitter& em = scene.emitters[k];
  const EmitterPlane ep(em);
  VolumeCounts vc;
  const auto keys = visit_edge_volumes(
      scene, vols, vc,
      [&](EdgeId e, const std::vector<EdgeId>& ex, std::vector<std::array<int, 3>>& found, VolumeCounts& c) {
        for (size_t i = 0; i < ex.size(); ++i)
          for (size_t j = i + 1; j < ex.size(); ++j) {
            const EdgeId a = ex[i], b = ex[j];
            if (adjacent(scene, a, b) || parallel(scene, a, b)) continue;
            std::array<int, 3> key{e, a, b};
            std::sort(key.begin(), key.end());
            ++c.quadrics;
            const auto q =
                EeeQuadric::of(segment_of(scene, key[0]), segment_of(scene, key[1]), segment_of(scene, key[2]));
            if (!q || q->valid().empty()) continue;
            if (emitter_on_one_side(*q, em)) {
              ++c.culled;
              continue;
            }
            if (q->valid_part_meets(ep.frame, ep.outline)) found.push_back(key);
          }
      });
  std::vector<EeeSurface> out;
  std::vector<std::optional<EeeQuadric>> quadrics(keys.size());
  tbb::parallel_for(tbb::blocked_range<size_t>(0, keys.size(), 16), [&](const tbb::blocked_range<size_t>& r) {
    for (size_t i = r.begin(); i < r.end(); ++i)
      quadrics[i] =
          EeeQuadric::of(segment_of(scene, keys[i][0]), segment_of(scene, keys[i][1]), segment_of(scene, keys[i][2]));
  });
  for (size_t i = 0; i < keys.size(); ++i) {
    const auto& key = keys[i];
    EeeSurface S{Generator{}, std::move(*quadrics[i])};
    S.generator.type = SurfaceType::EEE;
    S.generator.emitter = k;
    S.generator.ids = key;
    S.generator.surface = first_surface_id + int(out.size());
    S.edges = key;
    out.push_back(std::move(S));
  }
  if (counts) {
    counts->queue += vc.queue, counts->candidates += vc.candidates, counts->examined += vc.examined;
    counts->quadrics += vc.quadrics, counts->culled += vc.culled, counts->surfaces += long(out.size());
    counts->time_eee_identify_s += since(t0);
  }
  return out;
}

void insert_eee_surfaces(const Scene& scene, const EeeCaster& caster, const std::vector<EeeSurface>& surfaces,
                         const std::function<ReceiverMesh*(PolygonId)>& receiver, EeeCounts& counts) {
  auto t = Clock::now();
  std::vector<std::vector<EeeEvent>> events(surfaces.size());
  struct Local {
    EeeScratch scratch;
    EeeCastCounters counters;
  };
  tbb::enumerable_thread_specific<Local> locals;
  tbb::parallel_for(tbb::blocked_range<size_t>(0, surfaces.size(), 4), [&](const tbb::blocked_range<size_t>& r) {
    Local& l = locals.local();
    for (size_t i = r.begin(); i < r.end(); ++i) caster.cast(surfaces[i], l.scratch, l.counters, events[i]);
  });
  for (const Local& l : locals) {
    counts.cast.surfaces += l.counters.surfaces, counts.cast.polygons_tested += l.counters.polygons_tested;
    counts.cast.pieces += l.counters.pieces, counts.cast.events += l.counters.events;
  }
  counts.time_cast_s += since(t);
  t = Clock::now();
  // Each receiver gets its pieces in surface order; the receivers are filled in parallel (a mesh
  // depends only on the sequence of its own insertions, so not on the schedule).
  struct Receiving {
    ReceiverMesh* mesh;
    std::vector<std::pair<size_t, size_t>> pieces;  // (surface, event)
    long arcs = 0, dropped = 0;
  };
  std::vector<Receiving> receiving;
  std::vector<int> slot(scene.polygons.size(), -1);
  for (size_t i = 0; i < surfaces.size(); ++i)
    for (size_t j = 0; j < events[i].size(); ++j) {
      const EeeEvent& ev = events[i][j];
      (surfaces[i].emitter_edge() ? counts.eeee_segments : counts.eee_segments) += 1;
      int& r = slot[size_t(ev.receiver)];
      if (r < 0) {
        ReceiverMesh* mesh = receiver(ev.receiver);
        if (!mesh) continue;
        r = int(receiving.size());
        receiving.push_back({mesh, {}});
      }
      receiving[size_t(r)].pieces.push_back({i, j});
    }
  std::stable_sort(receiving.begin(), receiving.end(),  // the busiest first (balance only)
                   [](const Receiving& x, const Receiving& y) { return x.pieces.size() > y.pieces.size(); });
  tbb::parallel_for(
      tbb::blocked_range<size_t>(0, receiving.size(), 1),
      [&](const tbb::blocked_range<size_t>& range) {
        for (size_t ri = range.begin(); ri < range.end(); ++ri) {
          Receiving& R = receiving[ri];
          ReceiverMesh* mesh = R.mesh;
          const ReceiverFrame& f = mesh->frame();
          Box2 box;
          for (const Vec2& p : mesh->outline()) box.extend(p);
          box = box.inflated(0.01 * box.diagonal());
          for (const auto& [i, j] : R.pieces) {
            const EeeSurface& S = surfaces[i];
            const EeeEvent& ev = events[i][j];
            const Conic q = S.quadric.trace(f);
            const Vec2 a = f.to_2d(ev.a), b = f.to_2d(ev.b), mid = f.to_2d(ev.mid);
            if ((b - a).norm() <= mesh->snap_tolerance()) continue;
            const std::vector<Curve> arcs = conic_arc_between(q, a, b, mid, box.lo, box.hi);
            if (arcs.empty()) {
              ++R.dropped;
              continue;
            }
            // An E_eEE piece at its emitter vertex (t = 0 or 1) starts at the vertex tagged with
            // both EV wedges there (§3.3.1), the same point however its two constructions round.
            auto joined = [&](double tt, const Vec2& p) {
              if (!S.emitter_edge() || !(tt == 0.0 || tt == 1.0)) return VertexHandle();
              const auto& tags = S.end_tags[tt == 0.0 ? 0 : 1];
              if (tags[0] < 0) return VertexHandle();
              return mesh->find_vertex_with_tags({tags[0], tags[1]}, p, 1e3 * mesh->snap_tolerance());
            };
            const VertexHandle js = joined(ev.t0, a), jt = joined(ev.t1, b);
            for (size_t k = 0; k < arcs.size(); ++k) {
              InsertHint h = mesh->last_hint();
              if (k == 0) h.join_source = js;
              if (k + 1 == arcs.size()) h.join_target = jt;
              mesh->insert(arcs[k], S.generator, h);
              ++R.arcs;
            }
          }
        }
      },
      tbb::simple_partitioner());
  for (const Receiving& R : receiving) counts.arcs += R.arcs, counts.dropped += R.dropped;
  counts.time_insert_s += since(t);
}

}  // namespace penumbra

// Emitter EV wedges (paper §3.2.1; events/wedge.h emitter_ev_wedges) against brute-force
// enumeration of the real events: every (emitter vertex, scene edge) and (emitter edge, scene
// vertex) pair is judged from the geometry, and emitter_ev_wedges must return exactly the real
// ones, with their planes, blocker features and maximal flags. A pair is real when its blocker
// feature is in front of the emitter and the plane supports the object there (NOTES §1), or,
// for a vertex, when the vertex is on its object's outline seen from the emitter edge (the
// events the verifier found missing, docs/ARCHITECTURE.md events/). The oracle decides support
// its own way, by exact orient3d signs of points of the object next to the feature:
//   - at an edge: each polygon at it contributes the side of a point just inside it next to the
//     edge's midpoint (which of the two points beside the edge is inside: the exact
//     point-in-polygon test, not the polygon's orientation);
//   - at a vertex: each edge at it the side of its other end, and a polygon straddles the plane
//     when a point just off the vertex along the plane's trace on the polygon lies inside it.
// Its incidences come from the polygons' own vertex and edge lists (not SceneAdjacency). Pairs
// within rounding of a decision (a face within 1e-7 of the plane, a feature within 1e-8 of the
// emitter plane) are counted apart, not judged; they must stay rare.
#include <gtest/gtest.h>

#include <map>
#include <tuple>

#include "events/wedge.h"
#include "oracle_scenes.h"
#include "scene/adjacency.h"

namespace penumbra {
namespace {

using testing::side_of_polygon;

struct Incidence {
  std::vector<std::vector<PolygonId>> edge_polygons, vertex_polygons;
  std::vector<std::vector<EdgeId>> vertex_edges;
  explicit Incidence(const Scene& s)
      : edge_polygons(s.edges.size()), vertex_polygons(s.vertices.size()), vertex_edges(s.vertices.size()) {
    for (PolygonId p = 0; p < PolygonId(s.polygons.size()); ++p) {
      for (EdgeId e : s.polygons[p].edges) edge_polygons[e].push_back(p);
      for (VertexId v : s.polygons[p].vertices) vertex_polygons[v].push_back(p);
    }
    for (EdgeId e = 0; e < EdgeId(s.edges.size()); ++e) {
      vertex_edges[s.edges[e].v0].push_back(e);
      vertex_edges[s.edges[e].v1].push_back(e);
    }
  }
};

// A sign with a rounding band: +1 / -1, 0 when |r| <= zero (in the plane), `kUnsure` between.
constexpr int kUnsure = 7;
int banded(int exact_sign, double r, double zero, double sure) {
  if (std::abs(r) <= zero) return 0;
  if (std::abs(r) < sure) return kUnsure;
  return exact_sign;
}

// Combine sides: the common non-zero side, 0 if none, 2 if two differ, kUnsure if any is unsure.
int combine(const std::vector<int>& sides) {
  int side = 0;
  bool unsure = false;
  for (int s : sides) {
    if (s == kUnsure) unsure = true;
    if (s == 0 || s == kUnsure) continue;
    if (side != 0 && s != side) return 2;  // straddles, whatever the unsure ones say
    side = s;
  }
  return unsure ? kUnsure : side;
}

struct Verdict {
  bool unsure = false;
  const char* why = "";  // what made it unsure
  bool real = false;
  bool maximal = false;
  bool maximal_unsure = false;
  Vec3 blk_a, blk_b;  // the blocker feature's part in front of the emitter
};

struct Oracle {
  const Scene& s;
  const Incidence inc;
  const Emitter& em;
  double scale;
  Oracle(const Scene& scene, EmitterId k)
      : s(scene), inc(scene), em(scene.emitters[k]), scale(std::max(1e-300, scene.bounds().extent())) {}

  double height(const Vec3& x) const { return em.normal.dot(x) - em.offset; }

  // Side of q relative to the plane through p0, p1, p2 (unit normal n), banded by distance / size.
  int side(const Vec3& p0, const Vec3& p1, const Vec3& p2, const Vec3& n, const Vec3& q, double size, double zero,
           double sure) const {
    return banded(orient3d(p0, p1, p2, q), n.dot(q - p0) / size, zero, sure);
  }

  // The emitter's side of a plane through emitter feature points: its other vertices' signs.
  int emitter_side(const Vec3& p0, const Vec3& p1, const Vec3& p2, const Vec3& n, std::vector<int> skip) const {
    std::vector<int> sides;
    for (int j = 0; j < int(em.vertices.size()); ++j)
      if (std::find(skip.begin(), skip.end(), j) == skip.end())
        sides.push_back(side(p0, p1, p2, n, em.vertices[j], scale, 1e-12, 1e-8));
    const int c = combine(sides);
    return c == 2 ? 0 : c;  // cut by the plane: no side
  }

  // Emitter vertex i x scene edge e.
  Verdict vertex_edge(int i, EdgeId e) const {
    Verdict v;
    const Vec3 sv = em.vertices[i];
    Vec3 a = s.vertices[s.edges[e].v0], b = s.vertices[s.edges[e].v1];
    const double ha = height(a), hb = height(b), hmax = std::max(ha, hb);
    if (hmax <= 1e-10 * scale) return v;  // not in front of the emitter: no event
    if (hmax < 1e-8 * scale) return v.unsure = true, v.why = "feature within rounding of the emitter plane", v;
    if (ha < 0) a = a + (b - a) * (-ha / (hb - ha));
    if (hb < 0) b = b + (a - b) * (-hb / (ha - hb));
    v.blk_a = a, v.blk_b = b;
    const Vec3 nn = (a - sv).cross(b - sv);
    if (nn.norm() <= 1e-9 * (a - sv).norm() * (b - sv).norm())
      return v.unsure = true, v.why = "generator on the feature line", v;  // s near e's line
    const Vec3 n = nn.normalized();
    const Vec3 m = 0.5 * (s.vertices[s.edges[e].v0] + s.vertices[s.edges[e].v1]);
    const double len = (s.vertices[s.edges[e].v1] - s.vertices[s.edges[e].v0]).norm(), delta = 1e-4 * len;
    std::vector<int> sides;
    for (PolygonId f : inc.edge_polygons[e]) {
      const Vec3 w = s.polygons[f].normal.cross(b - a).normalized();
      const Vec3 q1 = m + delta * w, q2 = m - delta * w;
      const bool in1 = side_of_polygon(s, f, q1) == PolygonSide::Inside,
                 in2 = side_of_polygon(s, f, q2) == PolygonSide::Inside;
      if (in1 == in2)
        return v.unsure = true, v.why = "sliver next to the edge", v;  // a sliver: both or neither point inside
      sides.push_back(side(sv, a, b, n, in1 ? q1 : q2, delta, 1e-12, 1e-7));
    }
    const int blocker = combine(sides);
    if (blocker == kUnsure) return v.unsure = true, v.why = "a face within rounding of the plane", v;
    v.real = blocker != 2;
    const int es = emitter_side(sv, a, b, n, {i});
    v.maximal_unsure = es == kUnsure;
    v.maximal = v.real && es != 0 && blocker != 0 && es == -blocker;
    return v;
  }

  // Does polygon f lie on one side of the plane (n) near its vertex x? 0 coplanar / on one side,
  // 2 straddling, kUnsure.
  int straddles(PolygonId f, VertexId x, const Vec3& n) const {
    const Polygon& p = s.polygons[f];
    const double c = std::abs(p.normal.dot(n));
    if (1 - c <= 1e-9) return 0;  // the polygon's own plane
    if (1 - c < 1e-6) return kUnsure;
    const Vec3 pv = s.vertices[x];
    double shortest = INFINITY;
    const int m = int(p.vertices.size());
    for (int k = 0; k < m; ++k)
      if (p.vertices[k] == x) {
        shortest = std::min(shortest, (s.vertices[p.vertices[(k + 1) % m]] - pv).norm());
        shortest = std::min(shortest, (s.vertices[p.vertices[(k + m - 1) % m]] - pv).norm());
      }
    const double delta = 1e-4 * shortest;
    const Vec3 d = n.cross(p.normal).normalized();
    for (const Vec3& q : {Vec3(pv + delta * d), Vec3(pv - delta * d)}) {
      // On an edge of f at x (the plane holds that edge): not through f's interior there.
      const double off = testing::distance_to_outline(s, f, q);
      if (off <= 1e-9 * delta) continue;
      if (off < 1e-6 * delta) return kUnsure;
      if (side_of_polygon(s, f, q) == PolygonSide::Inside) return 2;
    }
    return 0;
  }

  // Is vertex x on its object's outline seen from point y: a boundary edge at x, or an edge at x
  // whose two polygons face y oppositely (kUnsure when y is within rounding of one's plane).
  int silhouette_from(VertexId x, const Vec3& y) const {
    bool unsure = false;
    for (EdgeId e : inc.vertex_edges[x]) {
      const auto& ps = inc.edge_polygons[e];
      if (ps.size() == 1) return 1;
      if (ps.size() != 2) continue;
      int facing[2];
      for (int k = 0; k < 2; ++k) {
        const std::vector<Vec3> pts = testing::polygon_points(s, ps[k]);
        const Vec3 nk = newell_vector(pts).normalized();
        const double h = nk.dot(y - pts[0]);
        if (std::abs(h) < 1e-9 * scale) unsure = true;
        facing[k] = h > 0;
      }
      if (facing[0] != facing[1]) return 1;
    }
    return unsure ? kUnsure : 0;
  }

  // Emitter edge i (vertices i, i+1) x scene vertex x.
  Verdict edge_vertex(int i, VertexId x) const {
    Verdict v;
    const int m = int(em.vertices.size());
    const Vec3 a = em.vertices[i], b = em.vertices[(i + 1) % m], pv = s.vertices[x];
    v.blk_a = v.blk_b = pv;
    const double h = height(pv);
    if (h <= 1e-10 * scale) return v;
    if (h < 1e-8 * scale) return v.unsure = true, v.why = "feature within rounding of the emitter plane", v;
    const Vec3 nn = (b - a).cross(pv - a);
    if (nn.norm() <= 1e-9 * (b - a).norm() * (pv - a).norm())
      return v.unsure = true, v.why = "generator on the feature line", v;
    const Vec3 n = nn.normalized();
    std::vector<int> edge_sides;
    for (EdgeId e : inc.vertex_edges[x]) {
      const Vec3 w = s.vertices[s.edges[e].v0 == x ? s.edges[e].v1 : s.edges[e].v0];
      edge_sides.push_back(side(a, b, pv, n, w, (w - pv).norm(), 1e-12, 1e-7));
    }
    const int blocker = combine(edge_sides);
    bool cut = blocker == 2, unsure = blocker == kUnsure;
    for (PolygonId f : inc.vertex_polygons[x]) {
      const int st = straddles(f, x, n);
      cut |= st == 2, unsure |= st == kUnsure;
    }
    if (unsure && !cut) return v.unsure = true, v.why = "an edge or face at the vertex within rounding of the plane", v;
    const bool supported = !cut;
    int outline = 0;
    for (const Vec3& y : {a, b, Vec3(0.5 * (a + b))}) {
      const int o = silhouette_from(x, y);
      if (o == 1) outline = 1;
      if (o == kUnsure && outline == 0) outline = kUnsure;
    }
    if (!supported && outline == kUnsure)
      return v.unsure = true, v.why = "the emitter edge within rounding of a face plane at the vertex", v;
    v.real = supported || outline == 1;
    const int es = emitter_side(a, b, pv, n, {i, (i + 1) % m});
    v.maximal_unsure = es == kUnsure;
    v.maximal = supported && es != 0 && blocker != 0 && es == -blocker;
    return v;
  }
};

struct Tally {
  long judged = 0, real = 0, unsure = 0, maximal = 0;
  std::map<std::string, long> why;
};

void check_emitter_ev(const Scene& scene, Tally& t) {
  const SceneAdjacency adj(scene);
  for (EmitterId k = 0; k < EmitterId(scene.emitters.size()); ++k) {
    const Oracle o(scene, k);
    constexpr int kFirst = 100;
    WedgeCounts counts;
    const std::vector<Wedge> got = emitter_ev_wedges(scene, adj, k, kFirst, &counts);
    std::map<std::tuple<int, int, int>, const Wedge*> index;
    long vertex_edge = 0, edge_vertex = 0, maximal = 0;
    for (size_t w = 0; w < got.size(); ++w) {
      const Generator& g = got[w].generator;
      EXPECT_EQ(g.surface, kFirst + int(w));
      EXPECT_EQ(g.emitter, k);
      EXPECT_TRUE(index.insert({{int(g.type), g.ids[0], g.ids[1]}, &got[w]}).second) << "listed twice";
      vertex_edge += g.type == SurfaceType::EmitterVertexEdge;
      edge_vertex += g.type == SurfaceType::EmitterEdgeVertex;
      maximal += g.maximal;
    }
    EXPECT_EQ(counts.emitter_vertex_edge, vertex_edge);
    EXPECT_EQ(counts.emitter_edge_vertex, edge_vertex);
    EXPECT_EQ(counts.maximal, maximal);
    EXPECT_EQ(vertex_edge + edge_vertex, long(got.size()));

    const double tol = 1e-12 * o.scale;
    auto judge = [&](SurfaceType type, int i, int feature, const Verdict& v, const Vec3& g0) {
      const auto it = index.find({int(type), i, feature});
      const Wedge* w = it == index.end() ? nullptr : it->second;
      if (v.unsure) return ++t.unsure, ++t.why[v.why], void();
      ++t.judged;
      t.real += v.real;
      t.maximal += v.maximal;
      const char* what = type == SurfaceType::EmitterVertexEdge ? "emitter vertex x edge" : "emitter edge x vertex";
      EXPECT_EQ(w != nullptr, v.real) << scene.source << " emitter " << k << ": " << what << " (" << i << ", "
                                      << feature << ") is " << (v.real ? "" : "not ") << "a real event";
      if (!w || !v.real) return;
      if (!v.maximal_unsure) {
        EXPECT_EQ(w->generator.maximal, v.maximal)
            << scene.source << ": " << what << " (" << i << ", " << feature << ") maximal";
      }
      EXPECT_LE((w->blk_a - v.blk_a).norm(), tol) << scene.source << ": " << what << " blocker feature";
      EXPECT_LE((w->blk_b - v.blk_b).norm(), tol) << scene.source << ": " << what << " blocker feature";
      // The plane holds the generator and the blocker feature.
      for (const Vec3& x : {g0, w->gen_b, w->blk_a, w->blk_b})
        EXPECT_LE(std::abs(w->normal.dot(x) - w->offset), 1e-9 * o.scale) << scene.source << ": " << what;
      EXPECT_NEAR(w->normal.norm(), 1.0, 1e-12);
    };
    const int m = int(scene.emitters[k].vertices.size());
    for (int i = 0; i < m; ++i)
      for (EdgeId e = 0; e < EdgeId(scene.edges.size()); ++e)
        judge(SurfaceType::EmitterVertexEdge, i, e, o.vertex_edge(i, e), scene.emitters[k].vertices[i]);
    for (int i = 0; i < m; ++i)
      for (VertexId x = 0; x < VertexId(scene.vertices.size()); ++x) {
        if (o.inc.vertex_polygons[x].empty()) continue;  // no polygon uses it: not a scene feature
        judge(SurfaceType::EmitterEdgeVertex, i, x, o.edge_vertex(i, x), scene.emitters[k].vertices[i]);
      }
    // Nothing listed that is not a pair of the enumeration (ids in range, used vertices).
    for (const Wedge& w : got) {
      const Generator& g = w.generator;
      EXPECT_TRUE(g.ids[0] >= 0 && g.ids[0] < m);
      if (g.type == SurfaceType::EmitterEdgeVertex) { EXPECT_FALSE(o.inc.vertex_polygons[g.ids[1]].empty()); }
    }
  }
}

void expect_mostly_judged(const Tally& t, const std::string& what) {
  EXPECT_GT(t.real, 0) << what;
  EXPECT_GT(t.judged - t.real, 0) << what;
  EXPECT_LT(t.unsure, t.judged / 100 + 8) << what << ": too many pairs within rounding of a decision";
  std::printf("%s: %ld pairs judged (%ld real events, %ld maximal), %ld within rounding of a decision\n", what.c_str(),
              t.judged, t.real, t.maximal, t.unsure);
  for (const auto& [why, n] : t.why) std::printf("  %ld: %s\n", n, why.c_str());
}

TEST(EmitterEvEnumeration, MatchesBruteForceOnRandomBlocks) {
  Tally t;
  for (unsigned seed = 1; seed <= 12; ++seed) check_emitter_ev(testing::random_blocks_scene(seed), t);
  expect_mostly_judged(t, "random blocks");
}

TEST(EmitterEvEnumeration, MatchesBruteForceOnBuiltins) {
  Tally t;
  for (const char* name : {"simple", "table", "desk", "desk-chair", "2desks", "cornell", "office-1"})
    check_emitter_ev(make_builtin_scene(name), t);
  expect_mostly_judged(t, "builtins");
}

TEST(EmitterEvEnumeration, MatchesBruteForceOnSharedModels) {
  if (!testing::have_shared_scenes()) GTEST_SKIP() << "needs ../shared/scenes";
  Tally t;
  for (const char* m : {"adjacent", "backface-light", "circle-light", "contact-shadow", "coplanar", "cube", "eee-test",
                        "four-boxes", "four-lights", "light-split", "penetrating-cube"})
    check_emitter_ev(load_scene(testing::shared_dir() + "/scenes/peer-models/" + m + ".obj"), t);
  expect_mostly_judged(t, "peer models");
}

}  // namespace
}  // namespace penumbra

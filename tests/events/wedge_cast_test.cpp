// Casting EV wedges (paper §3.2.1, Fig. 3; events/wedge_cast.h) against brute force: rays of the
// wedge's family R(t) (origin O(t) through the blocker feature F(t)) sampled along t, each
// intersected with every polygon of the scene — ray/plane intersection, then the exact
// point-in-polygon test in the polygon's plane; no voxel grid, no plane cut, no 2-D sweep.
// Along a ray, the event is seen on the first polygon hit beyond the feature when nothing is
// hit before it (an occluder) or at it (a contact ends the event); the polygons at the blocker
// feature are left out, as the caster leaves them out (they touch the wedge only there). The
// caster's segments must say the same at every sampled ray: a segment covering t exactly when
// an event is seen there, on that polygon, through that point. Rays within rounding of a
// decision (a hit within 1e-6 of the scene size of its polygon's outline, two hits at one
// depth, a hit at the feature within 1e-6) are counted, not judged.
#include <gtest/gtest.h>

#include <random>

#include "events/voxel_grid.h"
#include "events/wedge.h"
#include "events/wedge_cast.h"
#include "oracle_scenes.h"
#include "scene/adjacency.h"

namespace penumbra {
namespace {

struct Seen {
  bool unsure = false;
  PolygonId polygon = -1;  // -1: no event on this ray
  Vec3 point = Vec3::Zero();
};

// The polygons the caster leaves out: those at the blocker feature (scanned from the polygons'
// own lists).
std::vector<bool> at_feature(const Scene& s, const Wedge& w) {
  std::vector<bool> out(s.polygons.size(), false);
  for (PolygonId p = 0; p < PolygonId(s.polygons.size()); ++p) {
    const Polygon& poly = s.polygons[p];
    if (w.generator.type == SurfaceType::EmitterVertexEdge)
      out[p] = std::find(poly.edges.begin(), poly.edges.end(), w.generator.ids[1]) != poly.edges.end();
    else
      out[p] = std::find(poly.vertices.begin(), poly.vertices.end(), w.generator.ids[1]) != poly.vertices.end();
  }
  return out;
}

Seen brute_force_ray(const Scene& s, const Wedge& w, const std::vector<bool>& skip, double t, double scale) {
  const Vec3 O = w.origin(t), F = w.feature(t), r = F - O;
  const double rl = r.norm();
  struct Hit {
    double lambda;
    PolygonId p;
    Vec3 x;
    bool near_outline;
  };
  std::vector<Hit> hits;
  for (PolygonId p = 0; p < PolygonId(s.polygons.size()); ++p) {
    if (skip[p]) continue;
    const Polygon& poly = s.polygons[p];
    const double den = poly.normal.dot(r);
    if (std::abs(den) <= 1e-12 * rl) continue;  // the ray runs along the polygon's plane
    const double lambda = (poly.offset - poly.normal.dot(O)) / den;
    if (!(lambda * rl > 1e-9 * scale)) continue;  // behind the origin, or at it (the emitter)
    const Vec3 x = O + lambda * r;
    const bool near = testing::distance_to_outline(s, p, x) < 1e-6 * scale;
    if (!near && testing::side_of_polygon(s, p, x) != PolygonSide::Inside) continue;
    hits.push_back({lambda, p, x, near});
  }
  std::sort(hits.begin(), hits.end(), [](const Hit& a, const Hit& b) { return a.lambda < b.lambda; });
  Seen seen;
  if (hits.empty()) return seen;
  const Hit& h = hits[0];
  const double gap = hits.size() > 1 ? (hits[1].lambda - h.lambda) * rl : INFINITY;
  if (h.near_outline || gap < 1e-6 * scale) return seen.unsure = true, seen;
  if (h.lambda * rl < 1e-6 * scale) return seen.unsure = true, seen;  // near the generator
  const double beyond = (h.lambda - 1) * rl;                          // distance past the feature
  if (std::abs(beyond) < 1e-6 * scale && std::abs(beyond) > 1e-12 * scale) return seen.unsure = true, seen;
  if (beyond > 1e-12 * scale) seen.polygon = h.p, seen.point = h.x;  // else occluded or a contact
  return seen;
}

struct Tally {
  long rays = 0, seen = 0, unsure = 0, wedges = 0, events = 0;
};

void check_cast(const Scene& scene, int stride, Tally& tally) {
  const double scale = scene.bounds().extent();
  const SceneAdjacency adj(scene);
  const VoxelGrid grid(scene);
  const WedgeCaster caster(scene, adj, &grid);
  CastScratch scratch;
  CastCounters counters;
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(0, 1);
  for (EmitterId k = 0; k < EmitterId(scene.emitters.size()); ++k) {
    const std::vector<Wedge> wedges = emitter_ev_wedges(scene, adj, k, 0, nullptr);
    for (size_t wi = 0; wi < wedges.size(); wi += stride) {
      const Wedge& w = wedges[wi];
      std::vector<EventSegment> segs;
      caster.cast(w, scratch, counters, segs);
      ++tally.wedges;
      tally.events += long(segs.size());
      const std::vector<bool> skip = at_feature(scene, w);
      std::vector<double> ts;
      for (int i = 0; i < 12; ++i) ts.push_back(u(rng));
      for (const EventSegment& e : segs) ts.push_back(0.5 * (e.t0 + e.t1));
      for (double t : ts) {
        // Near a segment's end the receiver changes: either answer is right there.
        bool near_end = t < 1e-6 || t > 1 - 1e-6;
        for (const EventSegment& e : segs) near_end |= std::abs(t - e.t0) < 1e-6 || std::abs(t - e.t1) < 1e-6;
        if (near_end) continue;
        const Seen truth = brute_force_ray(scene, w, skip, t, scale);
        ++tally.rays;
        if (truth.unsure) {
          ++tally.unsure;
          continue;
        }
        const EventSegment* cover = nullptr;
        int covering = 0;
        for (const EventSegment& e : segs)
          if (std::min(e.t0, e.t1) < t && t < std::max(e.t0, e.t1)) cover = &e, ++covering;
        EXPECT_LE(covering, 1) << scene.source << ": wedge " << wi << " has overlapping segments at t = " << t;
        const std::string where = scene.source + ": wedge " + std::to_string(wi) + " (type " +
                                  std::to_string(int(w.generator.type)) + ", ids " +
                                  std::to_string(w.generator.ids[0]) + ", " + std::to_string(w.generator.ids[1]) +
                                  ") ray t = " + std::to_string(t);
        if (truth.polygon < 0) {
          EXPECT_EQ(cover, nullptr) << where << ": no event is seen along the ray, the caster has one on polygon "
                                    << (cover ? cover->receiver : -1);
          continue;
        }
        ++tally.seen;
        ASSERT_NE(cover, nullptr) << where << ": the event is seen on polygon " << truth.polygon << " at "
                                  << truth.point.transpose() << ", the caster has no segment there";
        EXPECT_EQ(cover->receiver, truth.polygon) << where;
        EXPECT_LE(testing::distance_to_segment(truth.point, cover->a, cover->b), 1e-7 * scale)
            << where << ": the hit " << truth.point.transpose() << " is off the segment " << cover->a.transpose()
            << " -- " << cover->b.transpose();
      }
    }
  }
}

void expect_mostly_judged(const Tally& t, const std::string& what) {
  EXPECT_GT(t.seen, 0) << what;
  EXPECT_GT(t.rays - t.seen - t.unsure, 0) << what << ": no occluded ray";
  EXPECT_LT(t.unsure, t.rays / 10 + 8) << what << ": too many rays within rounding of a decision";
  std::printf("%s: %ld wedges cast (%ld segments), %ld rays judged (%ld see an event), %ld within rounding\n",
              what.c_str(), t.wedges, t.events, t.rays - t.unsure, t.seen, t.unsure);
}

TEST(WedgeCast, MatchesBruteForceRaysOnRandomBlocks) {
  Tally t;
  for (unsigned seed = 1; seed <= 8; ++seed) check_cast(testing::random_blocks_scene(seed), 1, t);
  expect_mostly_judged(t, "random blocks");
}

TEST(WedgeCast, MatchesBruteForceRaysOnBuiltins) {
  Tally t;
  check_cast(make_builtin_scene("simple"), 1, t);
  check_cast(make_builtin_scene("table"), 1, t);
  check_cast(make_builtin_scene("cornell"), 2, t);
  check_cast(make_builtin_scene("desk"), 5, t);
  expect_mostly_judged(t, "builtins");
}

TEST(WedgeCast, MatchesBruteForceRaysOnSharedModels) {
  if (!testing::have_shared_scenes()) GTEST_SKIP() << "needs ../shared/scenes";
  Tally t;
  for (const char* m :
       {"adjacent", "contact-shadow", "coplanar", "cube", "four-boxes", "eee-test", "light-split", "four-lights"})
    check_cast(load_scene(testing::shared_dir() + "/scenes/peer-models/" + m + ".obj"), 1, t);
  expect_mostly_judged(t, "peer models");
}

}  // namespace
}  // namespace penumbra

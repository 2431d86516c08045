// Casting an EV wedge through the scene (paper §3.2.1, Fig. 3): the wedge is extended and
// clipped to the scene bounds, scan-converted over the voxel grid for candidate polygons (or all
// polygons, --no-grid), each candidate is cut by the wedge plane into segments, and the 2-D
// visibility step on the wedge plane — the nearest envelope seen along the wedge's rays, the
// paper's modified Atherton–Weiler — keeps only the visible parts: those first hit beyond the
// blocker feature by rays that reach the feature unobstructed. The result is the discontinuity
// segments to insert into the receivers' meshes.
#pragma once
#include <cstdint>
#include <vector>

#include "events/voxel_grid.h"
#include "events/wedge.h"

namespace penumbra {

struct EventSegment {
  PolygonId receiver = -1;
  Vec3 a, b;              // on the receiver's plane, ordered by increasing ray parameter
  double t0 = 0, t1 = 0;  // the wedge ray parameters of a and b
};

struct CastCounters {
  long wedges = 0;
  long polygons_tested = 0;  // the paper's l, summed over wedges
  long segments = 0;         // the paper's m (wedge/polygon intersection pieces), summed
  long max_segments = 0;     // max m
  long events = 0;           // visible segments produced
};

// Per-thread scratch for casting (grid stamps and buffers), so casting needs no allocation per
// wedge once warm and the grid stays const.
struct CastScratch {
  std::vector<uint32_t> stamp;
  uint32_t query = 0;
  std::vector<PolygonId> candidates, more;
  struct Piece {
    PolygonId polygon;
    Vec3 x0, x1;
    double t0, t1;
  };
  std::vector<Piece> pieces;
  long tested = 0;  // polygons cut in the last collection
  // A visible run: rays t0..t1 first hit the piece x0..x1 (at rays pt0, pt1) of the polygon
  // beyond the feature.
  struct Run {
    PolygonId polygon;
    Vec3 x0, x1;
    double t0, t1;
    double pt0, pt1;
  };
  std::vector<Run> runs, other_runs;
  std::vector<double> breaks;
  std::vector<std::vector<Vec3>> regions;
  std::vector<std::pair<Vec3, Vec3>> cuts;
  std::vector<double> heights;
  std::vector<std::pair<double, Vec3>> crossings;
};

class WedgeCaster {
 public:
  // `grid` may be null: every polygon is then tested (the paper's NoGrid column).
  WedgeCaster(const Scene& scene, const SceneAdjacency& adj, const VoxelGrid* grid);
  void cast(const Wedge& wedge, CastScratch& scratch, CastCounters& counters, std::vector<EventSegment>& out) const;

 private:
  // The candidate region(s) of a wedge, clipped to the scene box (convex polygons).
  void regions(const Wedge& w, std::vector<std::vector<Vec3>>& out) const;
  bool incident(const Wedge& w, PolygonId p) const;
  // The pieces of the candidates cut by the wedge plane with the plane's own vertices on side
  // `on_side`, clipped to the ray cones (into s.pieces); true when a vertex lay on the plane.
  bool collect_pieces(const Wedge& w, int on_side, CastScratch& s) const;
  // The visible runs of s.pieces (the 2-D visibility step).
  void visible_runs(const Wedge& w, CastScratch& s, std::vector<CastScratch::Run>& runs) const;
  // Where ray t meets the run's piece.
  Vec3 point_on(const Wedge& w, const CastScratch::Run& r, double t) const;
  const Scene& scene_;
  const SceneAdjacency& adj_;
  const VoxelGrid* grid_;
  Bounds3 box_;
  double scale_;
};

}  // namespace penumbra

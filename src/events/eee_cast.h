// Casting an EEE discontinuity surface through the scene (paper §3.3.2 "Casting EEE surfaces,
// visibility processing, and EEE curve insertion", Fig. 6). The surface is the part of the ruled
// quadric of three lines (events/eee_quadric.h) swept by its rulings R(t), t the first-edge
// parameter; each ruling is followed from the emitter (where it leaves the emitter polygon, or
// its point on the emitter edge for an E_eEE surface) through the three edges and beyond.
//
// The rulings' intersections with a scene polygon form, in (t, d) space — d the height above the
// emitter plane, which grows along every ruling in front of the emitter — curves over intervals
// of t: the intervals end where the ruling crosses the polygon's boundary (where a boundary edge
// meets the quadric, a quadratic along the edge) or becomes parallel to its plane. The line
// sweep of Fig. 6 then runs over the elementary intervals between all interval ends; inside one,
// for non-interpenetrating input, the order along d cannot change, so the ruling at its middle
// decides: a polygon hit below the farthest of the three edges occludes the event, and the first
// polygon hit beyond it receives it. Runs of one receiver give the visible pieces, inserted into
// that receiver's mesh as the conic the quadric leaves on its plane.
//
// A ruling is an event only where it meets each scene edge as a silhouette edge (the edge's two
// faces on opposite sides of it, so the ruling grazes the object there), and only inside the
// emitter polygon; the t where those conditions can change (a ruling in a face's plane, on the
// emitter's boundary) are breaks of the sweep too.
#pragma once
#include <array>
#include <cstdint>
#include <vector>

#include "events/eee_quadric.h"
#include "events/voxel_grid.h"
#include "events/wedge.h"

namespace penumbra {

// One EEE surface: an E_eEE surface (emitter edge ids[0] × scene edges ids[1], ids[2]; the
// quadric's first edge is the emitter edge) or a non-emitter EEE surface (scene edges ids[0..2],
// the first of them the quadric's first edge).
struct EeeSurface {
  Generator generator;
  EeeQuadric quadric;
  // The scene edges of the quadric's three lines, -1 for the emitter edge.
  std::array<EdgeId, 3> edges{-1, -1, -1};
  // E_eEE: the surface ids of the two emitter EV wedges (s, e1), (s, e2) at the emitter vertex s
  // at t = 0 and at t = 1 (-1: none); the mesh vertex tagged with both is where the conic starts
  // (§3.3.1).
  std::array<std::array<int, 2>, 2> end_tags{{{-1, -1}, {-1, -1}}};
  bool emitter_edge() const { return generator.type == SurfaceType::EeEE; }
};

// A visible piece of an EEE surface on one receiver: the rulings t0 .. t1 hit it at a .. b; `mid`
// is the hit of the middle ruling (which side of the conic the piece runs on).
struct EeeEvent {
  PolygonId receiver = -1;
  double t0 = 0, t1 = 0;
  Vec3 a, b, mid;
};

struct EeeCastCounters {
  long surfaces = 0;
  long polygons_tested = 0;  // candidate polygons intersected with the quadric
  long pieces = 0;           // (polygon, t-interval) curves of the (t, d) sweep
  long events = 0;           // visible pieces produced
};

struct EeeScratch {
  std::vector<uint32_t> stamp, cell_stamp;  // per polygon, per voxel (VoxelGrid::polygons_in_region)
  uint32_t query = 0;
  std::vector<PolygonId> candidates, more;
  struct Piece {
    PolygonId polygon;
    double t0, t1;
  };
  std::vector<Piece> pieces;
  std::vector<double> breaks, local;
  std::vector<std::array<double, 2>> at;  // Q at a polygon's vertices
  // The candidate search: each chunk's region (its box and its face planes in region_planes),
  // and the one being built.
  struct Region {
    Bounds3 box;
    size_t first, count;
  };
  std::vector<Region> regions;
  std::vector<size_t> found_in;  // per candidate, the region whose voxels listed it
  std::vector<VoxelGrid::HalfSpace> region_planes, planes;
};

class EeeCaster {
 public:
  // `grid` may be null: every polygon is then a candidate.
  EeeCaster(const Scene& scene, const SceneAdjacency& adj, const VoxelGrid* grid);
  void cast(const EeeSurface& surface, EeeScratch& scratch, EeeCastCounters& counters,
            std::vector<EeeEvent>& out) const;

 private:
  const Scene& scene_;
  const SceneAdjacency& adj_;
  const VoxelGrid* grid_;
  std::vector<Bounds3> polygon_box_;
  Bounds3 box_;
  double scale_;
};

}  // namespace penumbra

// The regular voxel grid of paper §3.2.1 ([AmW87]): built once per scene, every polygon listed
// in the voxels its bounding box overlaps (refined by a plane/box test). A discontinuity surface
// is cast by scan-converting its clipped wedge polygon over the grid: the polygons of the voxels
// it passes through are the candidates, each reported once per query.
//
// Resolution: about kCellsPerPolygon cells per polygon in total, distributed along the axes in
// proportion to the scene's extent (cubic-ish cells), at most kMaxCellsPerAxis per axis. With
// ~2 cells per polygon a wedge's candidate list stays small (paper Table 1's l) while the grid's
// memory stays linear in n.
#pragma once
#include <cstdint>
#include <vector>

#include "geometry/vec.h"
#include "scene/scene.h"

namespace penumbra {

class VoxelGrid {
 public:
  static constexpr double kCellsPerPolygon = 8;
  static constexpr int kMaxCellsPerAxis = 256;

  explicit VoxelGrid(const Scene& scene);

  // Candidates for a convex planar polygon (e.g. a wedge clipped to the scene bounds): every
  // polygon in a voxel the polygon meets, each once. `stamp` is caller scratch of size
  // polygon_count() (zero-initialised), `query` a per-caller counter; together they avoid
  // clearing between queries and keep the grid const (thread-safe).
  void polygons_near_convex_polygon(const std::vector<Vec3>& poly, const Vec3& normal, std::vector<uint32_t>& stamp,
                                    uint32_t& query, std::vector<PolygonId>& out) const;

  // Every polygon listed in a voxel that the box overlaps, each once, increasing (same scratch rules).
  void polygons_in_box(const Bounds3& box, std::vector<uint32_t>& stamp, uint32_t& query,
                       std::vector<PolygonId>& out) const;

  // A half-space n.x <= d.
  struct HalfSpace {
    Vec3 n;
    double d;
  };
  // Every polygon listed in a voxel that the box overlaps and that is not wholly outside one of
  // the half-spaces, each once, unsorted (same scratch rules). The voxels are visited by columns
  // along the dominant axis of the first half-space's normal, each column cut to the voxels the
  // half-spaces leave, so a thin slab costs its area in voxels, not the box's volume. Voxels
  // within `tol` of a half-space count as meeting it. `cell_stamp` (optional caller scratch,
  // sized to cell_count() here) skips the voxels already read with this query value and stamps
  // those it reads: queries that share one value (the caller steps `query` back between them, as
  // the chunks of one EEE cast do) then read each voxel once. Use it with every query of a stamp.
  void polygons_in_region(const Bounds3& box, const std::vector<HalfSpace>& planes, double tol,
                          std::vector<uint32_t>& stamp, uint32_t& query, std::vector<PolygonId>& out,
                          std::vector<uint32_t>* cell_stamp = nullptr) const;

  const Bounds3& bounds() const { return bounds_; }
  Eigen::Vector3i resolution() const { return res_; }
  size_t polygon_count() const { return n_polygons_; }
  size_t cell_count() const { return size_t(res_.x()) * res_.y() * res_.z(); }

 private:
  int cell_index(int i, int j, int k) const { return (k * res_.y() + j) * res_.x() + i; }
  // A box query's start: a new stamp, `out` cleared, the box's voxel range (false: it misses the
  // grid); and the polygons of voxel c not yet stamped, appended.
  bool start_box_query(const Bounds3& box, std::vector<uint32_t>& stamp, uint32_t& query, std::vector<PolygonId>& out,
                       Eigen::Vector3i& lo, Eigen::Vector3i& hi, std::vector<uint32_t>* cell_stamp = nullptr) const;
  void append_cell(int c, std::vector<uint32_t>& stamp, uint32_t query, std::vector<PolygonId>& out) const;
  Bounds3 bounds_;
  Eigen::Vector3i res_;
  Vec3 cell_size_;
  size_t n_polygons_ = 0;
  std::vector<uint32_t> cell_start_;  // CSR: polygons of cell c are ids_[cell_start_[c] .. cell_start_[c+1])
  std::vector<PolygonId> ids_;
  // Per polygon: the voxel range of its box and (CSR) the voxels it is listed in.
  std::vector<Eigen::Vector3i> polygon_lo_, polygon_hi_;
  std::vector<uint32_t> polygon_start_;
  std::vector<int> cells_;
};

// The edges of every polygon `polygons_in_box` lists for `box` (all of the scene's polygons
// without a grid), sorted and each once; `polygons` receives those polygons (sorted). Same scratch rules:
// `stamp` is resized to the grid's polygon count when it does not match.
void edges_of_polygons_in_box(const Scene& scene, const VoxelGrid* grid, const Bounds3& box,
                              std::vector<uint32_t>& stamp, uint32_t& query, std::vector<PolygonId>& polygons,
                              std::vector<EdgeId>& edges);

}  // namespace penumbra

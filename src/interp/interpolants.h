// Interpolant domains of the discontinuity mesh (paper §5.2, Fig. 10a–b): every receiver record
// (one receiver polygon, one emitter) gets a piecewise-polynomial approximation of its Eq. 1
// factor F = E / L, built from the exact per-face backprojections (never from sampled rays).
//
//  1. The penumbral groups (connected penumbral faces, events/) and their bounding boxes; with
//     them, the boxes of every other face that is not lit by the whole emitter (umbra).
//  2. Tensor-product domains: the receiver's bounding box is cut by the x and y extents of those
//     boxes (and by the trace of the emitter plane when it is axis-parallel) into a grid of
//     cells; the cells that lie inside the outline, meet no such box and lie wholly in front of
//     the emitter are regular unoccluded regions. Runs of cells are merged into rectangles. Each
//     gets a TensorInterpolant of the lowest degree whose error at check points (a 10 x 10 grid
//     of cell centres and the centres between nodes) is under half the tolerance, as in [DrFi93]; a rectangle that
//     needs more than the maximal degree is halved along its longer side and fitted again.
//  3. The rest of the receiver (penumbral group boxes, the light left around them, cells cut by
//     the outline or by the emitter plane) is triangulated by a constrained Delaunay
//     triangulation (CGAL) whose constraints are the mesh edges (curved edges polygonized within
//     a chord tolerance), the rectangles' sides and the emitter-plane trace, so every triangle
//     lies in one mesh face. Each triangle gets a QuadraticTriangle whose six node values are the
//     face's backprojection evaluated there (its analytic continuation, so a node on a D0 line
//     takes the value of its own side); a triangle whose error at 7 check points exceeds half the
//     tolerance is split 1-to-4, up to a maximal depth.
//
// The tolerance is relative to the receiver's peak unoccluded factor (17 x 17 samples of the
// whole emitter's F over its box). Queries are const and thread-safe.
#pragma once
#include <map>
#include <vector>

#include "backprojection/incremental.h"
#include "events/discontinuity_mesh.h"
#include "interp/polynomial.h"

namespace penumbra {

struct InterpolantOptions {
  double tolerance = 1e-3;        // max |interpolant - exact F| at check points, / receiver peak
  int max_tensor_degree = 8;      // per axis
  int max_depth = 6;              // rectangle halvings / triangle 1-to-4 splits
  double chord_tolerance = 1e-3;  // curved edges polygonized within this x receiver diagonal
  int threads = 0;                // 0: all cores
};

struct InterpolantStats {
  long receivers = 0;  // receiver records given interpolants (peak > 0)
  long penumbral_groups = 0;
  long tensor_domains = 0;         // rectangles after halvings
  long tensor_over_tolerance = 0;  // ... fitted at the maximal degree and depth, still over
  std::map<int, long> tensor_degrees;
  long base_triangles = 0;       // constrained triangulation, inside the quadratic region
  long quadratic_triangles = 0;  // after 1-to-4 splits
  long quadratic_over_tolerance = 0;
  long exact_evaluations = 0;                  // backprojection evaluations (Eq. 1) for nodes and checks
  double tensor_area = 0, quadratic_area = 0;  // m^2 of receiver covered by each kind
  double time_s = 0;
};

// The interpolants of one receiver record, on its mesh's 2-D frame.
class ReceiverInterpolant {
 public:
  struct Triangle {
    QuadraticTriangle q;
    int face = -1;  // mesh face whose backprojection gave the node values
  };
  const std::vector<Rect2>& group_boxes() const { return group_boxes_; }
  const std::vector<TensorInterpolant>& tensor() const { return tensor_; }
  const std::vector<Triangle>& triangles() const { return triangles_; }
  double peak() const { return peak_; }
  // F at q (2-D, the record's frame): the domain containing q (a point a rounding error outside
  // every domain takes the nearest triangle). 0 where the record receives nothing.
  double factor(const Vec2& q) const;

 private:
  friend class InterpolantBuilder;
  void build_lookup();
  std::vector<Rect2> group_boxes_;
  std::vector<TensorInterpolant> tensor_;
  std::vector<Triangle> triangles_;
  double peak_ = 0;
  // Uniform grid over the triangles' box: per cell, the triangles whose box meets it.
  Rect2 box_;
  int nx_ = 0, ny_ = 0;
  std::vector<std::vector<int>> cells_;
};

class InterpolantSet {
 public:
  // dm and bps must outlive the set; bps must have been computed for dm.
  static InterpolantSet build(const DiscontinuityMesh& dm, const MeshBackprojections& bps,
                              const InterpolantOptions& options, InterpolantStats* stats);
  const DiscontinuityMesh& mesh() const { return *dm_; }
  // Parallel to mesh().receivers().
  const std::vector<ReceiverInterpolant>& receivers() const { return receivers_; }
  const ReceiverInterpolant& of(const ReceiverRecord& r) const {
    return receivers_[size_t(&r - dm_->receivers().data())];
  }
  // Irradiance E at p on `polygon` with receiving normal n, summed over emitters (emitters
  // behind p or on the other side of the polygon give nothing).
  RGB irradiance(PolygonId polygon, const Vec3& p, const Vec3& n) const;

 private:
  const DiscontinuityMesh* dm_ = nullptr;
  std::vector<ReceiverInterpolant> receivers_;
};

}  // namespace penumbra

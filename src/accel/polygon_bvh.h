// A small bounding-volume hierarchy over the scene polygons' axis-aligned boxes, in double
// precision, for the blocker search of the explicit backprojection (paper §4: "the edges e lying
// between P and the emitter"). Queries take a convex polytope given by its planes and its box and
// return every polygon that may meet it: a node or polygon is rejected only when its box (or all
// its vertices) lies strictly outside one plane, with planes pushed outwards by a tolerance, so
// the answer is conservative (no false negatives, some false positives near the polytope's
// edges, which the exact clipping downstream discards).
#pragma once
#include <vector>

#include "geometry/vec.h"
#include "scene/scene.h"

namespace penumbra {

// A convex region {x : normal_k . x <= offset_k for all k}, with a bounding box.
struct ConvexRegion {
  struct Plane {
    Vec3 normal;
    double offset;
  };
  std::vector<Plane> planes;
  Bounds3 box;
};

struct PyramidQueryStats {
  long nodes_visited = 0;
  long polygons_tested = 0;  // polygons whose vertices were tested against the planes
  long polygons_found = 0;   // returned
  PyramidQueryStats& operator+=(const PyramidQueryStats& o) {
    nodes_visited += o.nodes_visited;
    polygons_tested += o.polygons_tested;
    polygons_found += o.polygons_found;
    return *this;
  }
};

class PolygonBvh {
 public:
  explicit PolygonBvh(const Scene& scene);
  // Appends to `out` every polygon that may intersect `region` (each once, in increasing id order).
  void query(const ConvexRegion& region, double tolerance, std::vector<PolygonId>& out, PyramidQueryStats* stats) const;

 private:
  struct Node {
    Bounds3 box;
    int left = -1, right = -1;  // children; both -1 for a leaf
    int first = 0, count = 0;   // leaf range in order_
  };
  int build(int first, int count, int depth);
  const Scene& scene_;
  std::vector<Bounds3> boxes_;
  std::vector<Vec3> centers_;
  std::vector<PolygonId> order_;
  std::vector<Node> nodes_;
};

}  // namespace penumbra

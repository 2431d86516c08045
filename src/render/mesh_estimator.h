// The exact mesh renderer's estimator (paper §5.1 "Computation of Images with Analytic Radiance
// Values"): at a shading point on a receiver polygon, for each emitter, find the receiver's mesh
// (DiscontinuityMesh::find), locate the point's face, evaluate the face's stored backprojection
// at the point and apply Eq. 1 — no scene query. A polygon that is not a receiver of an emitter
// gets nothing from it (it cannot see it). Per-thread state (the hints and the evaluation
// scratch) lives in a tbb::enumerable_thread_specific, so estimate() stays const and
// allocation-free once warm.
//
// The meshes may come in layers, each a DiscontinuityMesh of some of the emitters with its
// backprojections (a moving light, paper §5.2: the moved light's meshes are rebuilt per frame,
// the others' kept): the estimator sums the emitters in order whichever layer holds them, and
// numbers their receiver records as one mesh of all emitters would, so its values and regions
// are those of the single mesh.
#pragma once
#include <cmath>
#include <memory>
#include <vector>

#include "backprojection/incremental.h"
#include "events/discontinuity_mesh.h"
#include "render/estimator.h"

namespace penumbra {

// What point location reads of a DiscontinuityMesh's receiver meshes, built once per mesh (in
// parallel over receivers): per face its boundary as polylines (exact for straight edges), box
// and neighbours; per receiver a grid of cells, each either touched by an edge (or within twice
// the snap tolerance of one) or lying inside one face, which is stored. A point in an untouched
// cell is in that face and farther than the snap tolerance from every edge, so every locate
// path gives that face: the grid only answers sooner.
class MeshFaceIndex {
 public:
  MeshFaceIndex() = default;
  MeshFaceIndex(const DiscontinuityMesh& dm, int threads);
  struct FaceGeom {
    std::vector<std::vector<Vec2>> loops;
    Box2 box;
    std::vector<int> neighbours;
    bool straight = true;
  };
  struct Receiver {
    std::vector<FaceGeom> faces;   // per face (0, the unbounded face, unused)
    Vec2 centroid = Vec2::Zero();  // of the outline's vertices
    double size = 0;               // the outline's box diagonal
    // The cell grid over the outline's box: cell (i, j) holds the face it lies in, or -1.
    Vec2 origin = Vec2::Zero(), inv_cell = Vec2::Zero();
    int nx = 0, ny = 0;
    std::vector<int> cells;
    // The face of an untouched cell containing p, or -1 (then locate). Every cell index is
    // computed by this one monotone function of the coordinates, so a point inside a box maps
    // into the cells its box maps to.
    int cell_x(double x) const { return int(std::floor((x - origin.x()) * inv_cell.x())); }
    int cell_y(double y) const { return int(std::floor((y - origin.y()) * inv_cell.y())); }
    int face_at(const Vec2& p) const {
      const int i = cell_x(p.x()), j = cell_y(p.y());
      if (i < 0 || j < 0 || i >= nx || j >= ny) return -1;
      return cells[size_t(j) * size_t(nx) + size_t(i)];
    }
  };
  const Receiver& receiver(size_t ri) const { return receivers_[ri]; }
  size_t size() const { return receivers_.size(); }

 private:
  std::vector<Receiver> receivers_;
};

// One layer: meshes and backprojections of some emitters (every emitter in at most one layer).
struct MeshLayer {
  const DiscontinuityMesh* dm = nullptr;
  const MeshBackprojections* bps = nullptr;
  const MeshFaceIndex* faces = nullptr;  // null: the estimator builds it
};

// `dm` and `bps` must outlive the estimator; bps must have been computed for dm.
std::unique_ptr<IrradianceEstimator> make_mesh_estimator(const Scene& scene, const DiscontinuityMesh& dm,
                                                         const MeshBackprojections& bps);
// The same over layers (each must outlive the estimator); `scene` holds every emitter.
std::unique_ptr<IrradianceEstimator> make_mesh_estimator(const Scene& scene, const std::vector<MeshLayer>& layers,
                                                         int threads = 0);

// Everything the mesh method needs, owned together: the discontinuity mesh (all events the
// meshing stage knows), the faces' backprojections, the face index of point location, timings.
// build() returns the estimator (which refers to this object: keep it alive while rendering).
struct MeshForRendering {
  DiscontinuityMesh dm;
  MeshBackprojections bps;
  MeshFaceIndex faces;
  MeshingStats mesh_stats;
  BackprojectionStats bp_stats;
  double mesh_s = 0, faces_s = 0;
  // Meshes the emitters listed (empty: all) with their backprojections and face index. `index`,
  // when given, holds the scene's polygon index built beforehand (a moving light).
  void compute(const Scene& scene, const RayTracer& tracer, BpMethod method, int threads,
               const MeshingSceneIndex* index = nullptr, const std::vector<EmitterId>& emitters = {});
  MeshLayer layer() const { return {&dm, &bps, &faces}; }
  std::unique_ptr<IrradianceEstimator> build(const Scene& scene, const RayTracer& tracer, BpMethod method, int threads,
                                             const MeshingSceneIndex* index = nullptr);
};

// The face of `mesh` containing 2-D point p (a point on an edge or vertex takes a bounded face
// beside it); hint: a face to start the walk from; scratch: the caller's (one per thread).
FaceHandle locate_face(const ReceiverMesh& mesh, const Vec2& p, FaceHandle hint, LocateScratch& scratch);

}  // namespace penumbra

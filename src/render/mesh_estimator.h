// The exact mesh renderer's estimator (paper §5.1 "Computation of Images with Analytic Radiance
// Values"): at a shading point on a receiver polygon, for each emitter, find the receiver's mesh
// (DiscontinuityMesh::find), locate the point's face starting from the face this thread found
// last on that mesh (neighbouring pixels usually share a face), evaluate the face's stored
// backprojection at the point and apply Eq. 1 — no scene query. A polygon that is not a receiver
// of an emitter gets nothing from it (it cannot see it). Per-thread state (the hints and the
// evaluation scratch) lives in a tbb::enumerable_thread_specific, so estimate() stays const and
// allocation-free once warm.
#pragma once
#include <memory>

#include "backprojection/incremental.h"
#include "events/discontinuity_mesh.h"
#include "render/estimator.h"

namespace penumbra {

// `dm` and `bps` must outlive the estimator; bps must have been computed for dm.
std::unique_ptr<IrradianceEstimator> make_mesh_estimator(const Scene& scene, const DiscontinuityMesh& dm,
                                                         const MeshBackprojections& bps);

// Everything the mesh method needs, owned together: the discontinuity mesh (all events the
// meshing stage knows), the faces' backprojections, timings. build() returns the estimator
// (which refers to this object: keep it alive while rendering).
struct MeshForRendering {
  DiscontinuityMesh dm;
  MeshBackprojections bps;
  MeshingStats mesh_stats;
  BackprojectionStats bp_stats;
  double mesh_s = 0;
  // `index`, when given, holds the scene's polygon index built beforehand (a moving light).
  std::unique_ptr<IrradianceEstimator> build(const Scene& scene, const RayTracer& tracer, BpMethod method, int threads,
                                             const MeshingSceneIndex* index = nullptr);
};

// The face of `mesh` containing 2-D point p (a point on an edge or vertex takes a bounded face
// beside it); hint: a face to start the walk from; scratch: the caller's (one per thread).
FaceHandle locate_face(const ReceiverMesh& mesh, const Vec2& p, FaceHandle hint, LocateScratch& scratch);

}  // namespace penumbra

// The interpolant estimator (paper §5.2, "querying the interpolants using ray-casting"): at a
// shading point on a receiver polygon, the sum over emitters of L times the receiver record's
// interpolated Eq. 1 factor (interp/interpolants.h). No scene query and no backprojection at
// render time; its error against the explicit estimator measures the approximation.
#pragma once
#include <memory>

#include "interp/interpolants.h"
#include "render/estimator.h"
#include "render/mesh_estimator.h"

namespace penumbra {

// `set` must outlive the estimator.
std::unique_ptr<IrradianceEstimator> make_interp_estimator(const InterpolantSet& set);

// The mesh, its backprojections and their interpolants, owned together. build() returns the
// estimator (which refers to this object: keep it alive while rendering).
struct InterpForRendering {
  MeshForRendering mesh;
  InterpolantSet interpolants;
  InterpolantStats stats;
  std::unique_ptr<IrradianceEstimator> build(const Scene& scene, const RayTracer& tracer, BpMethod method,
                                             const InterpolantOptions& options);
};

}  // namespace penumbra

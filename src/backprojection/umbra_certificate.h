// A cheap exact certificate that a point sees nothing of an emitter, tried before the explicit
// backprojection (explicit.h) at the faces the incremental traversal computes from scratch.
//
// One convex polygon P hides the whole emitter E from q when q lies strictly on one side of P's
// plane, every emitter vertex strictly on the other, and the segment from q to each emitter
// vertex crosses P's plane strictly inside P. Proof: the central projection from q onto P's
// plane maps segments between points of E's side to segments, so the crossing points of the
// segments to the points of conv(E) fill the convex hull of the vertices' crossing points, which
// convex P contains; every segment from q to a point of E thus meets P before E. The explicit
// computation projects P (its plane misses q, and P lies in front of E's plane where the
// crossings are) or, for a front face of a closed object, the object's back faces, which cast the
// same shadow; E minus the union is empty either way, so its lists are empty_lists(emitter).
// All tests carry margins of 1e-9 of the scene size, far above the rounding of the doubles, so
// a "yes" holds exactly; a "no" only means the explicit computation decides.
#pragma once
#include "accel/ray_tracer.h"
#include "scene/scene.h"

namespace penumbra {

// The candidates for P are the polygons the rays from q to E's centroid and to its vertices hit
// first. tol: 1e-9 of the scene size.
bool umbra_by_one_blocker(const Scene& scene, const RayTracer& tracer, EmitterId k, const Vec3& q, double tol);

}  // namespace penumbra

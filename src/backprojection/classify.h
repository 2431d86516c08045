// Face classification, a reading of the backprojections (paper §3.2.1, §4): a face is light when
// its backprojection is the whole emitter (the receiver's horizon clips it only when Eq. 1 is
// evaluated, the same for every point), umbra when it is empty, penumbra otherwise. Penumbral
// groups are the connected penumbra faces of one receiver (Fig. 10a).
#pragma once

#include "backprojection/incremental.h"
#include "events/discontinuity_mesh.h"

namespace penumbra {

struct ClassificationStats {
  long light = 0, penumbra = 0, umbra = 0, penumbral_groups = 0;
};

// Sets every bounded face's class and every record's penumbral groups from the face's lists in
// `bps` (faces without lists stay Unknown, outside every group).
void classify_faces(DiscontinuityMesh& dm, const MeshBackprojections& bps, ClassificationStats* stats);

// Both stages after meshing: backproject_faces (incremental.h), then classify_faces (unless the
// method is None: the faces then stay Unknown). The classification counts and time go into
// `stats` too (time_s includes the classification).
MeshBackprojections compute_backprojections(DiscontinuityMesh& dm, const RayTracer& tracer, BpMethod method,
                                            int threads, BackprojectionStats* stats);

}  // namespace penumbra

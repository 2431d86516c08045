// The discontinuity mesh as JSON (`penumbra mesh -o MESH.json`), documented in
// docs/MESH_FORMAT.md: emitters, then one entry per (receiver polygon, emitter) mesh with its
// 3-D vertices, edges (surface type and generators; curved edges also as polylines) and faces
// (class, area, a point strictly inside, penumbral group).
#pragma once
#include <nlohmann/json.hpp>
#include <string>

#include "events/discontinuity_mesh.h"

namespace penumbra {

struct MeshBackprojections;

// With `bps`, each face also names its backprojection (an index into the top-level
// "backprojections" table, which holds each distinct list set once, as the store does).
nlohmann::json mesh_to_json(const DiscontinuityMesh& mesh, const MeshBackprojections* bps = nullptr);
// The paper's Table 1 statistics; with `timings` also the times (for --stats: the mesh file
// leaves them out, so the same input gives the same file).
nlohmann::json stats_to_json(const MeshingStats& stats, bool timings = true);

}  // namespace penumbra

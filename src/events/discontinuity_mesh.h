// The discontinuity-meshing pipeline (paper §3): for every emitter, every receiver polygon gets
// a ReceiverMesh into which the D0 contact lines, the emitter plane's trace and the visible parts
// of every discontinuity surface are inserted. Faces are classified light / penumbra / umbra
// later, from their backprojections (backprojection/classify.h). Emitters are independent (a mesh per receiver per
// emitter) and are processed in parallel; within one emitter wedges are cast in parallel and
// inserted in a fixed order, so the result is the same for any thread count.
//
// Event types plug into one path: each produces (receiver, segment or arc, Generator) items in a
// deterministic order, and insertion and statistics do not care which type made them.
#pragma once
#include <memory>
#include <string>
#include <vector>

#include "events/contacts.h"
#include "events/eee_surfaces.h"
#include "events/voxel_grid.h"
#include "events/wedge.h"
#include "mesh/receiver_mesh.h"
#include "scene/scene.h"

namespace penumbra {

struct MeshingOptions {
  bool use_grid = true;       // voxel grid for wedge casting (false: the paper's NoGrid)
  bool d0 = true;             // D0 contact lines
  bool emitter_ev = true;     // emitter EV wedges (vertex x edge, edge x vertex)
  bool nonemitter_ev = true;  // scene vertex x scene edge wedges whose plane cuts the emitter (§3.2.2)
  bool eeee = true;           // E_eEE surfaces: emitter edge x two skew scene edges (§3.3.1)
  bool eee = true;            // non-emitter EEE surfaces: three scene edges, cutting the emitter (§3.3.2)
  int threads = 0;            // 0: all cores
  bool progress = false;      // progress bar on stderr
  // The emitters to mesh (empty: all). The others get no receiver records, as if they received
  // nothing; a moving light (paper §5.2) re-meshes the moved one and keeps the others' meshes.
  std::vector<EmitterId> emitters;
};

// One receiver polygon's mesh for one emitter.
struct ReceiverRecord {
  PolygonId polygon = -1;
  EmitterId emitter = -1;
  Vec3 normal;  // of the receiving side (the side facing the emitter for two-sided polygons)
  std::unique_ptr<ReceiverMesh> mesh;
  std::vector<int> penumbral_group;  // per face: group id within this receiver, -1 if not penumbra
                                     // (filled with the classes, backprojection/classify.h)
};

struct MeshingStats {
  long n = 0, e = 0;  // input polygons, edges
  long emitters = 0;
  long s = 0;  // bounded mesh faces over all receivers
  long receivers = 0;
  double m_avg = 0;  // segments per wedge in the 2-D visibility step
  long m_max = 0;
  double l_avg = 0;  // polygons tested per wedge
  double p_avg = 0;  // faces crossed per insertion
  long insertions = 0;
  long wedges_emitter_vertex_edge = 0, wedges_emitter_edge_vertex = 0, wedges_maximal = 0;
  long wedge_candidates = 0, d0_segments = 0, event_segments = 0;
  bool grid = true;
  std::string grid_resolution;
  // Non-emitter EV surfaces (Table 2): vertices whose pyramid was traced, edges examined in them
  // (EV k = edges / vertices), wedges kept (EV Surf.), identification and casting time.
  long nonemitter_ev_vertices = 0, nonemitter_ev_edges_examined = 0, wedges_nonemitter_ev = 0,
       nonemitter_ev_segments = 0;
  double time_nonemitter_ev_s = 0, time_nonemitter_ev_cast_s = 0;
  // E_eEE and non-emitter EEE surfaces (Table 2's Queue EEE, EEE k, EEE Surf., EEE Time).
  EeeCounts eee;
  // Emitter-edge x vertex events in a receiver's own plane, made on it (events/receiver_horizon.h).
  long horizon_segments = 0;
  double time_s = 0, time_grid_s = 0, time_wedges_s = 0, time_cast_s = 0, time_insert_s = 0;
};

// What meshing needs of the scene's polygons alone, built once and shared by every mesh of the
// same polygons under other emitters (the moving light, paper §5.2): the voxel grid, the
// adjacency, the D0 / interpenetration contact lines and the vertices resting on another
// object's edge. Those two are found within a fraction of the scene's size (emitters included);
// a scene of another size recomputes them.
struct MeshingSceneIndex {
  MeshingSceneIndex(const Scene& scene, bool d0);
  VoxelGrid grid;
  SceneAdjacency adjacency;
  bool d0 = true;
  double scale = 0;  // scene.bounds().extent() the contacts and resting vertices were found at
  std::vector<ContactSegment> contacts;
  std::vector<char> resting;  // per vertex (vertices_resting_on_edges)
  double time_s = 0;
};

class DiscontinuityMesh {
 public:
  const Scene& scene() const { return *scene_; }
  const std::vector<ReceiverRecord>& receivers() const { return receivers_; }
  std::vector<ReceiverRecord>& receivers() { return receivers_; }
  // The record of (polygon, emitter), or null when the polygon receives nothing from it.
  const ReceiverRecord* find(PolygonId polygon, EmitterId emitter) const;
  // The wedges cast for each emitter; a mesh edge's wedge generator g is wedges(g.emitter)[g.surface].
  const std::vector<Wedge>& wedges(EmitterId k) const { return wedges_[k]; }

 private:
  friend DiscontinuityMesh build_discontinuity_mesh(const Scene&, const MeshingSceneIndex&, const MeshingOptions&,
                                                    MeshingStats*);
  const Scene* scene_ = nullptr;
  std::vector<ReceiverRecord> receivers_;   // ordered by (emitter, polygon)
  std::vector<int> index_;                  // emitter * n_polygons + polygon -> record, -1 none
  std::vector<std::vector<Wedge>> wedges_;  // per emitter
};

// Can polygon p receive light from emitter k: some part of it in front of the emitter, and some
// part of the emitter in front of its receiving side (either side when two-sided), beyond the
// distance `tol`.
bool receives_from(const Scene& scene, PolygonId p, EmitterId k, double tol, Vec3* receiving_normal);

DiscontinuityMesh build_discontinuity_mesh(const Scene& scene, const MeshingOptions& options, MeshingStats* stats);
// The same with the polygons' index built beforehand (for `scene`'s polygons; its emitters may
// differ from the scene the index was built with).
DiscontinuityMesh build_discontinuity_mesh(const Scene& scene, const MeshingSceneIndex& index,
                                           const MeshingOptions& options, MeshingStats* stats);

}  // namespace penumbra

// The moving light (paper §5.2, "the light source moves through the table scene"): one emitter
// translated along a path of keyframe offsets, an image per frame, each equal to render() of the
// scene with the light at that place. What the motion does not change is built once: the ray
// tracer (polygons only), the meshing index (voxel grid, adjacency, contact lines) and the
// camera's primary hits (render/renderer.h PrimaryHits), and (`mesh`) the meshes and
// backprojections of the emitters that do not move. Per frame the moved emitter's receivers,
// wedges, casting, insertion and backprojections are redone (`mesh`), and every cached hit is
// shaded again — which for the exact methods is the backprojection's evaluation (`mesh`) or
// computation (`explicit`) and Eq. 1, for `mc` its shadow rays.
#pragma once
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "accel/ray_tracer.h"
#include "backprojection/incremental.h"
#include "events/discontinuity_mesh.h"
#include "render/mesh_estimator.h"
#include "render/renderer.h"

namespace penumbra {

// Keyframe offsets of the emitter from its place in the scene, linear between them; frame i of
// N is at parameter i / (N - 1) along the keys (frame 0 at the first, frame N - 1 at the last).
struct LightPath {
  std::vector<Vec3> keys;
  Vec3 offset(int frame, int frames) const;
};

// "X,Y,Z[;X,Y,Z...]": InputError "--path: ..." naming what is wrong.
LightPath parse_light_path(const std::string& text);

// An emitter by name, or by index when `spec` is a non-negative integer no emitter is named;
// InputError naming the scene and listing its emitters otherwise.
EmitterId find_emitter(const Scene& scene, const std::string& spec);

// An output file name with one printf-style frame number, "%d", "%4d" or "%04d" (e.g.
// out/frame-%04d.png); InputError "-o: ..." for no or several conversions or another '%'.
class FramePattern {
 public:
  explicit FramePattern(const std::string& pattern);
  std::string path(int frame) const;

 private:
  std::string prefix_, suffix_;
  int width_ = 0;
  bool zero_ = false;
};

struct AnimationOptions {
  RenderOptions render;  // method: mesh | explicit | mc
  EmitterId emitter = 0;
  LightPath path;
  int frames = 1;
  BpMethod backprojection = BpMethod::Incremental;  // mesh: how the faces' lists are computed
};

// One frame's phases (seconds) and counts.
struct FrameStats {
  Vec3 offset = Vec3::Zero();
  double move_s = 0;       // the scene with the emitter moved
  double receivers_s = 0;  // mesh: the rest (receiver records, emitter-plane traces, the estimator's face index)
  // mesh: paper §3.2 — the EV wedges found (emitter and non-emitter), cast and inserted.
  double wedges_s = 0, cast_s = 0, insert_s = 0;
  double eee_s = 0;             // mesh: the E_eEE and EEE surfaces found, cast and inserted (§3.3)
  double backprojection_s = 0;  // mesh: the faces' backprojections and classes (§4.1)
  double shading_s = 0;         // estimator set-up and the pixel loop over the cached hits
  double total_s = 0;           // all of the above
  double cpu_s = 0;             // process CPU time over the frame, all threads (std::clock)
  MeshingStats mesh;            // mesh: the moved emitter's meshes
  BackprojectionStats bp;       // mesh: their backprojections
  RenderStats render;
  // mesh, several emitters: the unmoved emitters' meshes, kept from an earlier frame, or built
  // in this one (unmoved_built, unmoved_s; again whenever the scene's bounds change, since the
  // meshing and backprojection tolerances scale with its size).
  long unmoved_receivers = 0, unmoved_faces = 0;
  bool unmoved_built = false;
  double unmoved_s = 0;
};

class Animation {
 public:
  // Builds what every frame shares; InputError when the emitter, method or options are bad.
  Animation(const Scene& scene, const AnimationOptions& options);
  int frames() const { return options_.frames; }
  // Frame i in [0, frames()).
  Image frame(int i, FrameStats* stats = nullptr) const;
  // Frame i's scene: the emitter moved to the path's offset there.
  Scene frame_scene(int i) const;
  // The mesh method's structures of a frame's scene (every emitter's meshes: what frame() renders
  // from its kept and per-frame parts), built with the shared index and tracer; the returned
  // estimator refers to `mesh` and `moved`.
  std::unique_ptr<IrradianceEstimator> build_mesh(const Scene& moved, MeshForRendering& mesh) const;
  const RayTracer& tracer() const { return *tracer_; }
  // Time to build the shared structures, by part.
  double tracer_s() const { return tracer_s_; }
  double index_s() const { return index_s_; }
  double primary_s() const { return primary_s_; }
  const PrimaryHits& primary_hits() const { return hits_; }

 private:
  const Scene& scene_;
  AnimationOptions options_;
  std::unique_ptr<RayTracer> tracer_;
  std::unique_ptr<MeshingSceneIndex> index_;
  PrimaryHits hits_;
  double tracer_s_ = 0, index_s_ = 0, primary_s_ = 0;
  // The unmoved emitters' meshes and backprojections (paper §5.2: only what the light's motion
  // changes is recomputed), for frame scenes with the bounds they were built at.
  struct UnmovedLights {
    Bounds3 bounds;
    Scene scene;  // the frame scene they were built in (the meshes refer to it)
    MeshForRendering mesh;
  };
  std::shared_ptr<const UnmovedLights> unmoved_lights(const Scene& moved, FrameStats& stats) const;
  mutable std::mutex unmoved_mutex_;
  mutable std::shared_ptr<const UnmovedLights> unmoved_;
};

}  // namespace penumbra

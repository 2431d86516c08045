// The moving light (paper §5.2, render/animation.h). Oracles: `render` of the scene file written
// with the emitter at the frame's place (a frame must equal it: exact methods to 1e-9 relative,
// Monte Carlo identically for the seed), and the completeness verifier (the explicit
// backprojection at points of every face) on every frame's mesh.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "accel/ray_tracer.h"
#include "backprojection/classify.h"
#include "backprojection/verifier.h"
#include "io/scene_loader.h"
#include "render/animation.h"
#include "render/mesh_estimator.h"
#include "scene/builtin.h"
#include "scene/error.h"
#include "cli/test_support.h"

namespace penumbra {
namespace {

std::string num(double x) {
  char b[40];
  std::snprintf(b, sizeof b, "%.17g", x);
  return b;
}
std::string vec(const Vec3& v) { return "[" + num(v.x()) + "," + num(v.y()) + "," + num(v.z()) + "]"; }

// The light's polygon (facing down) offset by d, as JSON.
std::string lamp_polygon(const Vec3& d) {
  const Vec3 light[4] = {{1.6, 1.7, 3.0}, {1.6, 2.2, 3.0}, {2.4, 2.2, 3.0}, {2.4, 1.7, 3.0}};
  std::string em = "[";
  for (int i = 0; i < 4; ++i) em += (i ? "," : "") + vec(light[i] + d);
  return em + "]";
}

// A floor, a box standing on it (D0 contacts), a plate floating over both, and a small
// rectangular light above all polygons (so moving it changes the scene's bounds), offset by d.
std::string scene_json(const Vec3& d) {
  const std::string em = lamp_polygon(d);
  return R"({"objects": [
  {"name": "floor", "polygons": [[[0,0,0],[4,0,0],[4,4,0],[0,4,0]]], "reflectance": 0.8},
  {"name": "box", "box": {"min": [2.3,1.2,0], "max": [3.1,2.0,0.7]}, "reflectance": 0.6},
  {"name": "plate", "polygons": [[[1.2,1.4,1.5],[2.0,1.3,1.5],[2.1,2.1,1.6],[1.3,2.2,1.6]]], "two_sided": true, "reflectance": 0.5}],
 "emitters": [{"name": "lamp", "polygon": )" +
         em + R"(, "radiance": 10.0}],
 "cameras": [{"name": "view", "eye": [2,-2.5,3.2], "target": [2,2,0.3], "up": [0,0,1], "fov_deg": 55}]})";
}

std::string write_scene(const std::string& name, const std::string& text) {
  const std::filesystem::path dir = testing::temp_dir("animate");
  const std::string path = (dir / name).string();
  std::ofstream(path) << text;
  return path;
}

// Largest per-channel difference relative to the reference pixel, with a floor of 1e-6 of the
// image's peak (umbra pixels are 0 in both).
double worst_relative(const Image& a, const Image& b) {
  double peak = 0, worst = 0;
  for (const RGB& p : b.pixels()) peak = std::max(peak, p.maxCoeff());
  for (size_t i = 0; i < a.pixels().size(); ++i)
    worst = std::max(worst, (a.pixels()[i] - b.pixels()[i]).abs().maxCoeff() /
                                std::max(b.pixels()[i].abs().maxCoeff(), 1e-6 * peak));
  return worst;
}

std::unique_ptr<IrradianceEstimator> estimator_for(const std::string& method, const Scene& scene,
                                                   const RayTracer& tracer, int spp, MeshForRendering& mesh) {
  if (method == "mesh") return mesh.build(scene, tracer, BpMethod::Incremental, 2);
  return make_estimator(method, scene, tracer, spp);
}

class AnimateEqualsRender : public ::testing::TestWithParam<std::string> {};

TEST_P(AnimateEqualsRender, FirstMiddleLastFrames) {
  const std::string method = GetParam();
  const Scene base = load_scene(write_scene("base.json", scene_json(Vec3::Zero())));
  AnimationOptions ao;
  ao.path = parse_light_path("0,0,0;0.9,0.4,0.5;-0.5,0.6,-0.3");
  ao.frames = 7;
  ao.render.method = method;
  ao.render.width = method == "explicit" ? 40 : 64, ao.render.height = method == "explicit" ? 30 : 48;
  ao.render.spp = method == "mc" ? 4 : 8;  // 8: adaptive sampling stops some pixels after 4
  ao.render.threads = 2;
  ao.render.seed = 7;
  ao.emitter = find_emitter(base, "lamp");
  const Animation anim(base, ao);
  for (int i : {0, 3, 6}) {
    FrameStats fs;
    const Image frame = anim.frame(i, &fs);
    // The oracle: the scene file with the light written at the frame's place, rendered afresh.
    const Vec3 d = ao.path.offset(i, ao.frames);
    const Scene moved = load_scene(write_scene("frame.json", scene_json(d)));
    const RayTracer tracer(moved);
    MeshForRendering mesh;
    const auto est = estimator_for(method, moved, tracer, ao.render.spp, mesh);
    RenderStats rs;
    const Image ref = render(moved, tracer, est.get(), ao.render, &rs);
    ASSERT_EQ(frame.width(), ref.width());
    if (method == "mc") {
      for (size_t p = 0; p < ref.pixels().size(); ++p)
        ASSERT_TRUE((frame.pixels()[p] == ref.pixels()[p]).all()) << "frame " << i << " pixel " << p;
    } else {
      EXPECT_LE(worst_relative(frame, ref), 1e-9) << "frame " << i;
    }
    if (method == "mesh") {
      EXPECT_EQ(fs.mesh.s, mesh.mesh_stats.s) << "frame " << i;
      EXPECT_GT(fs.mesh.s, 20);
    }
    // Primary rays come from the cached hits: the frame traced none.
    EXPECT_EQ(fs.render.primary_rays, 0);
    EXPECT_EQ(fs.render.samples, rs.samples) << "frame " << i;
  }
  // The light moved: the frames differ.
  EXPECT_GT(worst_relative(anim.frame(0), anim.frame(6)), 1e-2);
}

INSTANTIATE_TEST_SUITE_P(Methods, AnimateEqualsRender, ::testing::Values("mesh", "explicit", "mc"));

// Two lights over the floor, box and plate of scene_json, inside a post that reaches above them
// (so moving the first light a little keeps the scene's bounds); the first moves by d.
std::string two_lights_json(const Vec3& d) {
  const std::string em = lamp_polygon(d);
  return R"({"objects": [
  {"name": "floor", "polygons": [[[0,0,0],[4,0,0],[4,4,0],[0,4,0]]], "reflectance": 0.8},
  {"name": "box", "box": {"min": [2.3,1.2,0], "max": [3.1,2.0,0.7]}, "reflectance": 0.6},
  {"name": "post", "box": {"min": [3.7,3.7,0], "max": [3.9,3.9,5.0]}, "reflectance": 0.4},
  {"name": "plate", "polygons": [[[1.2,1.4,1.5],[2.0,1.3,1.5],[2.1,2.1,1.6],[1.3,2.2,1.6]]], "two_sided": true, "reflectance": 0.5}],
 "emitters": [{"name": "lamp", "polygon": )" +
         em + R"(, "radiance": 10.0},
  {"name": "still", "polygon": [[0.6,2.6,2.5],[0.6,3.2,2.5],[1.1,3.2,2.5],[1.1,2.6,2.5]], "radiance": [6.0, 5.0, 4.0]}],
 "cameras": [{"name": "view", "eye": [2,-2.5,3.2], "target": [2,2,0.3], "up": [0,0,1], "fov_deg": 55}]})";
}

// The unmoved light's meshes and backprojections are built on the first frame and kept while
// the scene's bounds stay; the frame where the moved light rises above the post (bounds change,
// and with them every tolerance) builds them again. Every frame equals `render` of the scene
// file with the light there, and its faces are those of the whole mesh built afresh.
TEST(AnimateUnmovedLights, KeptMeshesGiveTheRenderOfEveryFrame) {
  const Scene base = load_scene(write_scene("two.json", two_lights_json(Vec3::Zero())));
  AnimationOptions ao;
  ao.path = parse_light_path("0,0,0;0.8,0.4,0.3;0.5,0.2,2.8");
  ao.frames = 5;
  ao.render.method = "mesh";
  ao.render.width = 48, ao.render.height = 36, ao.render.spp = 8;
  ao.render.threads = 2;
  ao.emitter = find_emitter(base, "lamp");
  const Animation anim(base, ao);
  for (int i = 0; i < ao.frames; ++i) {
    FrameStats fs;
    const Image frame = anim.frame(i, &fs);
    const Scene moved = load_scene(write_scene("two-frame.json", two_lights_json(ao.path.offset(i, ao.frames))));
    const RayTracer tracer(moved);
    MeshForRendering mesh;
    const auto est = mesh.build(moved, tracer, BpMethod::Incremental, 2);
    RenderStats rs;
    const Image ref = render(moved, tracer, est.get(), ao.render, &rs);
    EXPECT_LE(worst_relative(frame, ref), 1e-9) << "frame " << i;
    EXPECT_EQ(fs.render.samples, rs.samples) << "frame " << i;
    EXPECT_EQ(fs.mesh.s + fs.unmoved_faces, mesh.mesh_stats.s) << "frame " << i;
    EXPECT_GT(fs.unmoved_receivers, 0);
    EXPECT_EQ(fs.unmoved_built, i == 0 || i == 4) << "frame " << i;
  }
}

// Every frame's mesh, as the animation builds it (shared tracer and meshing index), checked by
// the verifier (the explicit backprojection at points of every face). It must verify exactly as
// the mesh built from scratch for the moved scene does: the animation adds no error of its own.
// Where the mesh lacks an event class it does not compute yet (E_eEE, EEE, non-emitter EV:
// docs/ARCHITECTURE.md), faces are incomplete; the counts are printed per frame, and with
// explicit lists per face (wrong only in the faces the mesh itself leaves incomplete).
struct Completeness {
  long faces = 0, complete = 0, complete_explicit = 0, frames_complete = 0;
};
Completeness verify_every_frame(const Scene& base, const std::string& path, int frames) {
  AnimationOptions ao;
  ao.path = parse_light_path(path);
  ao.frames = frames;
  ao.render.method = "mesh";
  ao.render.width = 8, ao.render.height = 8, ao.render.spp = 1;
  const Animation anim(base, ao);
  Completeness c;
  VerifyOptions vo;
  vo.points_per_face = 3;
  for (int i = 0; i < frames; ++i) {
    const Scene moved = anim.frame_scene(i);
    MeshForRendering mesh;
    anim.build_mesh(moved, mesh);
    const VerifyReport r = verify_backprojections(mesh.dm, mesh.bps, anim.tracer(), vo);
    // The oracle's view of the same frame from scratch: its own tracer, grid and contacts.
    const RayTracer tracer(moved);
    MeshForRendering fresh;
    fresh.build(moved, tracer, BpMethod::Incremental, 0);
    const VerifyReport f = verify_backprojections(fresh.dm, fresh.bps, tracer, vo);
    EXPECT_EQ(mesh.mesh_stats.s, fresh.mesh_stats.s) << base.source << " frame " << i;
    EXPECT_EQ(mesh.mesh_stats.insertions, fresh.mesh_stats.insertions) << base.source << " frame " << i;
    EXPECT_EQ(r.faces_checked, f.faces_checked) << base.source << " frame " << i;
    EXPECT_EQ(r.faces_complete, f.faces_complete) << base.source << " frame " << i;
    EXPECT_EQ(r.worst_relative_error, f.worst_relative_error) << base.source << " frame " << i;
    EXPECT_EQ(r.locate_disagreements, 0);
    const MeshBackprojections per_face =
        compute_backprojections(mesh.dm, anim.tracer(), BpMethod::Explicit, 0, nullptr);
    const VerifyReport e = verify_backprojections(mesh.dm, per_face, anim.tracer(), vo);
    c.faces += r.faces_checked, c.complete += r.faces_complete, c.complete_explicit += e.faces_complete;
    c.frames_complete += r.pass();
    std::printf("[ frames   ] %s frame %d: %ld of %ld faces complete (worst error %.3g); explicit lists %ld\n",
                base.source.c_str(), i, r.faces_complete, r.faces_checked, r.worst_relative_error, e.faces_complete);
    for (const IncompleteFace& x : e.incomplete)
      std::printf("             incomplete with explicit lists: polygon %d face %d: %s\n", x.polygon, x.face,
                  x.likely_missing.c_str());
  }
  std::printf("[ frames   ] %s: %ld of %d frames complete; faces complete %ld of %ld (explicit lists %ld)\n",
              base.source.c_str(), c.frames_complete, frames, c.complete, c.faces, c.complete_explicit);
  return c;
}

// A floor of four tiles meeting at the origin and a plate floating over it: one convex blocker,
// so D0 and emitter EV events make the complete mesh (paper §3.2.1). The light moves so that the
// shadow's edges sweep across the tiles' common vertex and their seams: events vanish from one
// tile and appear on the next. Every frame must be complete.
std::string tiles_json() {
  return R"({"objects": [
  {"name": "floor", "polygons": [[[0,0,0],[2,0,0],[2,2,0],[0,2,0]], [[-2,0,0],[0,0,0],[0,2,0],[-2,2,0]],
                                 [[-2,-2,0],[0,-2,0],[0,0,0],[-2,0,0]], [[0,-2,0],[2,-2,0],[2,0,0],[0,0,0]]]},
  {"name": "plate", "polygons": [[[-0.3,-0.4,1.0],[0.5,-0.3,1.0],[0.4,0.4,1.1],[-0.4,0.3,1.1]]], "two_sided": true}],
 "emitters": [{"name": "lamp", "polygon": [[-0.4,-0.25,3],[-0.4,0.25,3],[0.4,0.25,3],[0.4,-0.25,3]], "radiance": 10}],
 "cameras": [{"name": "view", "eye": [0,-4,4], "target": [0,0,0], "up": [0,0,1], "fov_deg": 50}]})";
}

TEST(AnimateCompleteness, ShadowSweepsAcrossAVertexEveryFrameComplete) {
  const Scene base = load_scene(write_scene("tiles.json", tiles_json()));
  const Completeness c = verify_every_frame(base, "-1.5,-1.2,0;1.5,1.0,0.4", 10);
  EXPECT_EQ(c.frames_complete, 10);
  EXPECT_EQ(c.complete, c.faces);
  EXPECT_GT(c.faces, 100);
}

TEST(AnimateCompleteness, BoxAndPlateEveryFrame) {
  // The plate's shadow swept from the floor over the box's top and side (two blockers: E_eEE
  // and non-emitter EV events, not computed yet, leave faces incomplete on some frames).
  const Scene base = load_scene(write_scene("sweep.json", scene_json(Vec3::Zero())));
  const Completeness c = verify_every_frame(base, "-0.8,0,0;1.4,0,0", 10);
  EXPECT_GT(c.faces, 200);
  RecordProperty("faces_complete", std::to_string(c.complete) + "/" + std::to_string(c.faces));
}

TEST(AnimateCompleteness, TableEveryFrame) {
  const Scene base = make_builtin_scene("table");
  const Completeness c = verify_every_frame(base, "-0.5,-0.3,0;0.5,0.3,0", 10);
  EXPECT_GT(c.faces, 500);
  RecordProperty("faces_complete", std::to_string(c.complete) + "/" + std::to_string(c.faces));
}

TEST(AnimateInput, PathFramesEmitterPattern) {
  const LightPath p = parse_light_path("0,0,0;1,2,3");
  ASSERT_EQ(p.keys.size(), 2u);
  EXPECT_EQ(p.offset(0, 5), Vec3(0, 0, 0));
  EXPECT_EQ(p.offset(4, 5), Vec3(1, 2, 3));
  EXPECT_TRUE(p.offset(2, 5).isApprox(Vec3(0.5, 1, 1.5)));
  const LightPath q = parse_light_path("0,0,0;1,0,0;1,1,0");
  EXPECT_TRUE(q.offset(1, 5).isApprox(Vec3(0.5, 0, 0)));
  EXPECT_EQ(q.offset(2, 5), Vec3(1, 0, 0));
  EXPECT_TRUE(q.offset(3, 5).isApprox(Vec3(1, 0.5, 0)));
  EXPECT_EQ(parse_light_path("1,2,3").offset(0, 1), Vec3(1, 2, 3));
  for (const char* bad : {"", "1,2", "1,2,3,4", "1,2,x", "1,2,3;", "1,2,3;;4,5,6", "nan,0,0", "1,2,3,", "1e999,0,0"})
    EXPECT_THROW(parse_light_path(bad), InputError) << bad;

  const Scene s = make_builtin_scene("table");
  EXPECT_EQ(find_emitter(s, "0"), 0);
  EXPECT_EQ(find_emitter(s, s.emitters[0].name), 0);
  EXPECT_THROW(find_emitter(s, "1"), InputError);
  EXPECT_THROW(find_emitter(s, "nosuch"), InputError);

  EXPECT_EQ(FramePattern("d/frame-%04d.png").path(7), "d/frame-0007.png");
  EXPECT_EQ(FramePattern("f%d.exr").path(12), "f12.exr");
  EXPECT_EQ(FramePattern("f%3d.exr").path(5), "f  5.exr");
  for (const char* bad : {"frame.png", "f-%04d-%d.png", "f-%s.png", "f-%04.png", "f-%%.png", "f%100d.png"})
    EXPECT_THROW(FramePattern{bad}, InputError) << bad;
}

}  // namespace
}  // namespace penumbra

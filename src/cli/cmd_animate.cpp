// `penumbra animate`: the moving light (paper §5.2) — one emitter translated along keyframe
// offsets, one image per frame, each the image `render` makes of the scene with the light there
// (render/animation.h). Frames are written whole or not at all: all of them are staged beside
// their destinations and renamed only once every frame has been written.
#include <cstdio>
#include <memory>

#include "cli/cli_util.h"
#include "cli/commands.h"
#include "io/image.h"
#include "io/output_file.h"
#include "render/animation.h"
#include "scene/error.h"

#include <tbb/task_arena.h>

namespace penumbra::cli {
namespace {

nlohmann::json phases_json(const FrameStats& f, double writing_s) {
  return {{"move_s", f.move_s},
          {"receivers_s", f.receivers_s},
          {"wedges_s", f.wedges_s},
          {"cast_s", f.cast_s},
          {"insert_s", f.insert_s},
          {"eee_s", f.eee_s},
          {"backprojection_s", f.backprojection_s},
          {"shading_s", f.shading_s},
          {"unmoved_lights_s", f.unmoved_s},
          {"writing_s", writing_s},
          {"total_s", f.total_s + writing_s},
          {"total_without_writing_s", f.total_s},
          {"cpu_without_writing_s", f.cpu_s}};
}

}  // namespace

void add_animate_command(CommandLine& cli) {
  auto* sub = cli.app().add_subcommand(
      "animate", "move a light along a path and render each frame (exact shadows every frame; paper 5.2)");
  struct Opts {
    std::string spec, path, emitter = "0", out, stats, bp = "incremental";
    int frames = -1;
    double exposure = 0;
    bool no_adaptive = false;
    RenderOptions r;
  };
  auto o = std::make_shared<Opts>();
  o->r.method = "mesh";
  o->r.spp = 4;
  sub->add_option("SCENE", o->spec, "scene: FILE.json, FILE.obj or builtin:NAME")->required();
  sub->add_option("--path", o->path,
                  "X,Y,Z[;X,Y,Z...]: the emitter's offsets from its place in the scene at keyframes, linear between "
                  "them (frame i of N at i/(N-1))")
      ->required();
  sub->add_option("--frames", o->frames, "number of frames N (at least 1)")->required();
  sub->add_option("--emitter", o->emitter, "the emitter that moves, by name or index (default: the first)");
  sub->add_option("--method", o->r.method,
                  "mesh (discontinuity mesh rebuilt per frame + stored backprojections), explicit, or mc")
      ->check(CLI::IsMember({"mesh", "explicit", "mc"}));
  sub->add_option("--backprojection", o->bp,
                  "mesh: how the faces' backprojections are computed (incremental or explicit)")
      ->check(CLI::IsMember({"incremental", "explicit"}));
  sub->add_option("--width", o->r.width, "image width")->check(CLI::Range(1, 65536));
  sub->add_option("--height", o->r.height, "image height")->check(CLI::Range(1, 65536));
  sub->add_option("--spp", o->r.spp, "samples per pixel (default 4); their primary hits are traced once")
      ->check(CLI::Range(1, 1 << 16));
  sub->add_flag("--no-adaptive", o->no_adaptive, "exact methods: take all spp samples in every pixel");
  sub->add_option("--camera", o->r.camera, "camera name (default: the scene's first)");
  sub->add_option("--threads", o->r.threads, "worker threads (0: all cores)")->check(CLI::NonNegativeNumber);
  sub->add_option("--seed", o->r.seed, "mc: random seed (every frame uses it, as `render --seed`)");
  sub->add_option("--exposure", o->exposure,
                  "PNG: scale before the sRGB curve (default: frame 0's automatic exposure, "
                  "kept for every frame)");
  sub->add_option("--stats", o->stats, "write per-frame phase times, their means and the mesh statistics as JSON");
  sub->add_option("-o,--output", o->out,
                  "frame files: a pattern with one %d, %Nd or %0Nd, .png or .exr (DIR/frame-%04d.png)")
      ->required();
  cli.add(sub, [o] {
    // Everything that can be wrong with the input is found before any frame is computed.
    const FramePattern pattern(o->out);
    check_image_path(pattern.path(0));
    check_output_path(pattern.path(0));
    if (!o->stats.empty()) check_output_path(o->stats);
    if (o->frames < 1) throw InputError("--frames: " + std::to_string(o->frames) + " (must be at least 1)");
    AnimationOptions ao;
    ao.path = parse_light_path(o->path);
    ao.frames = o->frames;
    ao.backprojection = parse_bp_method(o->bp);
    o->r.adaptive = !o->no_adaptive;
    ao.render = o->r;
    const Scene scene = load_and_warn(o->spec);
    ao.emitter = find_emitter(scene, o->emitter);
    const Animation anim(scene, ao);

    OutputFileSet files;
    double exposure = o->exposure;
    nlohmann::json frames = nlohmann::json::array();
    FrameStats sum;
    double writing_sum = 0;
    for (int i = 0; i < anim.frames(); ++i) {
      FrameStats fs;
      const Image img = anim.frame(i, &fs);
      const auto t = Clock::now();
      if (!(exposure > 0)) exposure = auto_exposure(img);
      write_image(img, files.stage(pattern.path(i)), exposure);
      const double writing_s = seconds_since(t);
      nlohmann::json f = phases_json(fs, writing_s);
      f["frame"] = i;
      f["offset"] = {fs.offset.x(), fs.offset.y(), fs.offset.z()};
      f["samples_per_pixel"] = fs.render.samples_per_pixel();
      f["shaded_points"] = fs.render.counters.points;
      if (ao.render.method == "mesh")
        f["mesh"] = {{"receivers", fs.mesh.receivers},
                     {"faces", fs.mesh.s},
                     {"light", fs.bp.faces_light},
                     {"penumbra", fs.bp.faces_penumbra},
                     {"umbra", fs.bp.faces_umbra},
                     {"penumbral_groups", fs.bp.penumbral_groups},
                     {"wedges", fs.mesh.wedges_emitter_vertex_edge + fs.mesh.wedges_emitter_edge_vertex},
                     {"event_segments", fs.mesh.event_segments},
                     {"insertions", fs.mesh.insertions},
                     {"bp_fallbacks", fs.bp.fallbacks},
                     {"distinct_backprojections", fs.bp.distinct},
                     {"unmoved_receivers", fs.unmoved_receivers},
                     {"unmoved_faces", fs.unmoved_faces},
                     {"unmoved_built", fs.unmoved_built}};
      frames.push_back(f);
      sum.move_s += fs.move_s, sum.receivers_s += fs.receivers_s, sum.wedges_s += fs.wedges_s, sum.cast_s += fs.cast_s;
      sum.insert_s += fs.insert_s, sum.eee_s += fs.eee_s, sum.backprojection_s += fs.backprojection_s,
          sum.shading_s += fs.shading_s;
      sum.unmoved_s += fs.unmoved_s;
      sum.total_s += fs.total_s, sum.cpu_s += fs.cpu_s, writing_sum += writing_s;
    }
    files.commit();
    const double n = anim.frames();
    FrameStats mean;
    mean.move_s = sum.move_s / n, mean.receivers_s = sum.receivers_s / n, mean.wedges_s = sum.wedges_s / n;
    mean.cast_s = sum.cast_s / n, mean.insert_s = sum.insert_s / n, mean.eee_s = sum.eee_s / n,
    mean.backprojection_s = sum.backprojection_s / n;
    mean.shading_s = sum.shading_s / n, mean.total_s = sum.total_s / n, mean.cpu_s = sum.cpu_s / n;
    mean.unmoved_s = sum.unmoved_s / n;
    if (!o->stats.empty()) {
      write_json_file({{"scene", scene.source},
                       {"method", ao.render.method},
                       {"emitter", scene.emitters[ao.emitter].name},
                       {"frames", anim.frames()},
                       {"width", ao.render.width},
                       {"height", ao.render.height},
                       {"spp", ao.render.spp},
                       {"adaptive", ao.render.adaptive},
                       {"threads", ao.render.threads > 0 ? ao.render.threads : tbb::this_task_arena::max_concurrency()},
                       {"setup",
                        {{"tracer_s", anim.tracer_s()},
                         {"meshing_index_s", anim.index_s()},
                         {"primary_hits_s", anim.primary_s()},
                         {"primary_hits", anim.primary_hits().size()}}},
                       {"mean", phases_json(mean, writing_sum / n)},
                       {"fps_without_writing", mean.total_s > 0 ? 1.0 / mean.total_s : 0.0},
                       {"per_frame", frames}},
                      o->stats);
    }
    std::printf("wrote %d frames %s .. %s (%dx%d, %s, %.1f ms per frame without writing, %.1f fps)\n", anim.frames(),
                pattern.path(0).c_str(), pattern.path(anim.frames() - 1).c_str(), ao.render.width, ao.render.height,
                ao.render.method.c_str(), 1e3 * mean.total_s, mean.total_s > 0 ? 1.0 / mean.total_s : 0.0);
    return 0;
  });
}

}  // namespace penumbra::cli

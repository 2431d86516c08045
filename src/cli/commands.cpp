#include "cli/commands.h"

#include <nlohmann/json.hpp>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <functional>
#include <iostream>
#include <map>
#include <memory>
#include <sstream>

#include "accel/ray_tracer.h"
#include "backprojection/explicit.h"
#include "backprojection/incremental.h"
#include "backprojection/instance.h"
#include "cli/cli_util.h"
#include "cli/csv.h"
#include "io/image.h"
#include "io/output_file.h"
#include "io/scene_loader.h"
#include "render/compare.h"
#include "render/estimator.h"
#include "render/interp_estimator.h"
#include "render/mesh_estimator.h"
#include "render/renderer.h"
#include "scene/builtin.h"
#include "scene/error.h"
#include "util/progress.h"
#include "util/random.h"

#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

namespace penumbra::cli {
namespace {

// ---- scenes -----------------------------------------------------------------------------------
void add_scenes(CommandLine& cli) {
  auto* sub = cli.app().add_subcommand("scenes", "list the built-in scenes with polygon, edge and emitter counts");
  cli.add(sub, [] {
    std::printf("%-18s %9s %9s %8s  %s\n", "scene", "polygons", "edges", "emitters", "description");
    for (const BuiltinInfo& info : builtin_scenes()) {
      const std::string name = info.name == "office-N" ? "office-10" : info.name;
      const Scene s = make_builtin_scene(name);
      std::printf("%-18s %9zu %9zu %8zu  %s\n", ("builtin:" + name).c_str(), s.polygons.size(), s.edges.size(),
                  s.emitters.size(), info.description.c_str());
    }
    return 0;
  });
}

// ---- info -------------------------------------------------------------------------------------
void add_info(CommandLine& cli) {
  auto* sub = cli.app().add_subcommand("info", "summarize a scene: counts, bounds, objects, emitters, cameras");
  auto spec = std::make_shared<std::string>();
  sub->add_option("SCENE", *spec, "scene: FILE.json, FILE.obj or builtin:NAME")->required();
  cli.add(sub, [spec] {
    const Scene s = load_and_warn(*spec);
    const Bounds3 b = s.bounds();
    size_t boundary = 0;
    for (const Edge& e : s.edges) boundary += e.polygons.size() == 1;
    std::printf(
        "scene     %s\npolygons  %zu\nvertices  %zu\nedges     %zu (%zu boundary)\nobjects   %zu\nemitters  %zu\n",
        s.source.c_str(), s.polygons.size(), s.vertices.size(), s.edges.size(), boundary, s.objects.size(),
        s.emitters.size());
    std::printf("bounds    [%g %g %g] - [%g %g %g]\n", b.lo.x(), b.lo.y(), b.lo.z(), b.hi.x(), b.hi.y(), b.hi.z());
    for (const Emitter& e : s.emitters)
      std::printf("emitter   %s: %zu vertices, area %g, radiance (%g %g %g)\n", e.name.c_str(), e.vertices.size(),
                  e.area, e.radiance[0], e.radiance[1], e.radiance[2]);
    for (const Camera& c : s.cameras)
      std::printf("camera    %s: eye (%g %g %g) target (%g %g %g) fov %g\n", c.name.c_str(), c.eye.x(), c.eye.y(),
                  c.eye.z(), c.target.x(), c.target.y(), c.target.z(), c.fov_deg);
    return 0;
  });
}

// ---- render -----------------------------------------------------------------------------------
void add_render(CommandLine& cli) {
  auto* sub =
      cli.app().add_subcommand("render", "render an image of direct light with exact (or Monte Carlo) soft shadows");
  struct Opts {
    std::string spec, out, stats, quantity = "radiance", bp = "incremental", filter = "box";
    double exposure = 0, filter_radius = 0, filter_alpha = 2;
    bool no_adaptive = false;
    std::vector<int> crop;
    RenderOptions r;
    InterpolantOptions interp;
  };
  auto o = std::make_shared<Opts>();
  o->r.spp = kImageSpp;
  sub->add_option("SCENE", o->spec, "scene: FILE.json, FILE.obj or builtin:NAME")->required();
  sub->add_option(
         "--method", o->r.method,
         "explicit (exact backprojection per pixel), mesh (discontinuity mesh + stored backprojections, exact), "
         "interp (the mesh's polynomial interpolants, paper 5.2), mc (Monte Carlo), primary (no shadows)")
      ->check(CLI::IsMember({"explicit", "mesh", "interp", "mc", "primary"}));
  sub->add_option("--tolerance", o->interp.tolerance,
                  "interp: interpolant error at check points, relative to each receiver's peak")
      ->check(CLI::PositiveNumber);
  sub->add_option("--backprojection", o->bp,
                  "mesh: how the faces' backprojections are computed (incremental or explicit)")
      ->check(CLI::IsMember({"incremental", "explicit"}));
  sub->add_option("--spp", o->r.spp,
                  "samples per pixel, stratified over its area (mc: one light sample per emitter with each)")
      ->check(CLI::Range(1, 1 << 24));
  sub->add_option("--filter", o->filter, "pixel filter as in pbrt-v3: box (default) or gaussian")
      ->check(CLI::IsMember({"box", "gaussian"}));
  sub->add_option("--filter-radius", o->filter_radius, "filter radius in pixels (default: box 0.5, gaussian 2)")
      ->check(CLI::PositiveNumber);
  sub->add_option("--filter-alpha", o->filter_alpha, "gaussian falloff alpha (default 2)")->check(CLI::PositiveNumber);
  sub->add_option("--crop", o->crop, "X,Y,W,H: render only that window of the image (same pixels as the full render)")
      ->delimiter(',')
      ->expected(4);
  sub->add_flag(
      "--no-adaptive", o->no_adaptive,
      "exact methods: take all spp samples in every pixel (default: stop after 4 where they share a mesh face "
      "or backprojection signature)");
  sub->add_option("--width", o->r.width, "image width")->check(CLI::Range(1, 65536));
  sub->add_option("--height", o->r.height, "image height")->check(CLI::Range(1, 65536));
  sub->add_option("--camera", o->r.camera, "camera name (default: the scene's first)");
  sub->add_option("--threads", o->r.threads, "worker threads (0: all cores)")->check(CLI::NonNegativeNumber);
  sub->add_option("--seed", o->r.seed, "mc: random seed (output is deterministic for a seed)");
  sub->add_option("--quantity", o->quantity, "radiance (rho*E/pi) or irradiance (E)")
      ->check(CLI::IsMember({"radiance", "irradiance"}));
  sub->add_option("--exposure", o->exposure, "PNG: scale before the sRGB curve (default: automatic)");
  sub->add_option("--stats", o->stats, "write timings and counts as JSON");
  sub->add_option("-o,--output", o->out, "output image, .exr (linear float) or .png (sRGB)")->required();
  cli.add(sub, [o] {
    const auto t0 = Clock::now();
    check_image_path(o->out);  // fail before rendering, not after
    check_output_path(o->out);
    if (!o->stats.empty()) check_output_path(o->stats);
    const Scene scene = load_and_warn(o->spec);
    const RayTracer tracer(scene);
    o->r.quantity = o->quantity == "irradiance" ? Quantity::Irradiance : Quantity::Radiance;
    o->r.progress = Progress::stderr_is_terminal();
    o->r.filter = PixelFilter::make(o->filter, o->filter_radius, o->filter_alpha);
    o->r.adaptive = !o->no_adaptive;
    if (!o->crop.empty()) o->r.crop = {o->crop[0], o->crop[1], o->crop[2], o->crop[3]};
    std::unique_ptr<IrradianceEstimator> est;
    MeshForRendering mesh;
    InterpForRendering interp;
    if (o->r.method == "mesh")
      est = mesh.build(scene, tracer, parse_bp_method(o->bp), o->r.threads);
    else if (o->r.method == "interp") {
      o->interp.threads = o->r.threads;
      est = interp.build(scene, tracer, parse_bp_method(o->bp), o->interp);
    } else if (o->r.method != "primary")
      est = make_estimator(o->r.method, scene, tracer, o->r.spp);
    RenderStats st;
    const Image img = render(scene, tracer, est.get(), o->r, &st);
    write_image(img, o->out, o->exposure > 0 ? o->exposure : auto_exposure(img));
    const double total = seconds_since(t0);
    if (!o->stats.empty()) {
      const double pts = std::max<long>(1, st.counters.points);
      const MeshForRendering& used = o->r.method == "interp" ? interp.mesh : mesh;
      write_json_file({{"method", o->r.method},
                       {"scene", scene.source},
                       {"width", o->r.width},
                       {"height", o->r.height},
                       {"spp", o->r.spp},
                       {"samples_taken", st.samples_per_pixel()},
                       {"filter", o->r.filter.name()},
                       {"filter_radius", o->r.filter.radius},
                       {"adaptive", o->r.adaptive},
                       {"pixels_refined", st.pixels_refined},
                       {"threads", o->r.threads > 0 ? o->r.threads : tbb::this_task_arena::max_concurrency()},
                       {"seed", o->r.seed},
                       {"time_s", total},
                       {"render_s", st.render_s},
                       {"primary_rays", st.primary_rays},
                       {"hits", st.hits},
                       {"shaded_points", st.counters.points},
                       {"shadow_rays", st.counters.shadow_rays},
                       {"rays", st.primary_rays + st.counters.shadow_rays},
                       {"shadow_rays_per_point", st.counters.shadow_rays / pts},
                       {"blockers_tested_per_point", st.counters.blockers_tested / pts},
                       {"mesh_s", used.mesh_s},
                       {"bp_s", used.bp_stats.time_s},
                       {"bp_method", used.bp_stats.method},
                       {"bp_fallbacks", used.bp_stats.fallbacks},
                       {"interp_s", interp.stats.time_s},
                       {"tensor_domains", interp.stats.tensor_domains},
                       {"quadratic_triangles", interp.stats.quadratic_triangles}},
                      o->stats);
    }
    std::printf("wrote %s (%dx%d, %s, %.2f s render, %.2f s total)\n", o->out.c_str(), o->r.width, o->r.height,
                o->r.method.c_str(), st.render_s, total);
    return 0;
  });
}

// ---- irradiance -------------------------------------------------------------------------------
void add_irradiance(CommandLine& cli) {
  auto* sub = cli.app().add_subcommand("irradiance", "irradiance at points read from CSV (x,y,z,nx,ny,nz)");
  struct Opts {
    std::string spec, in, out, method = "explicit";
    int spp = 4096;
    uint64_t seed = 1;
    int threads = 0;
  };
  auto o = std::make_shared<Opts>();
  sub->add_option("SCENE", o->spec, "scene: FILE.json, FILE.obj or builtin:NAME")->required();
  sub->add_option("--points", o->in, "input CSV with header x,y,z,nx,ny,nz")->required();
  sub->add_option("--method", o->method,
                  "explicit (exact), mesh (exact, from the discontinuity mesh; points on receivers) or mc")
      ->check(CLI::IsMember({"explicit", "mesh", "mc"}));
  sub->add_option("--spp", o->spp, "mc: samples per point per emitter")->check(CLI::PositiveNumber);
  sub->add_option("--seed", o->seed, "mc: random seed");
  sub->add_option("--threads", o->threads, "worker threads (0: all cores)")->check(CLI::NonNegativeNumber);
  sub->add_option("-o,--output", o->out, "output CSV: the input columns, irradiance, stderr (and per channel)")
      ->required();
  cli.add(sub, [o] {
    check_output_path(o->out);  // fail before computing, not after
    const Scene scene = load_and_warn(o->spec);
    const std::vector<ShadingPoint> pts = read_points_csv(o->in);
    const RayTracer tracer(scene);
    MeshForRendering mesh;
    const auto est = o->method == "mesh" ? mesh.build(scene, tracer, BpMethod::Incremental, o->threads)
                                         : make_estimator(o->method, scene, tracer, o->spp);
    std::vector<Estimate> res(pts.size());
    Progress progress("irradiance", long(pts.size()), Progress::stderr_is_terminal());
    tbb::task_arena arena(o->threads > 0 ? o->threads : tbb::task_arena::automatic);
    arena.execute([&] {
      tbb::parallel_for(size_t(0), pts.size(), [&](size_t i) {
        Pcg32 rng(o->seed, i);
        EstimatorCounters c;
        res[i] = est->estimate(pts[i], rng, c);
        progress.advance();
      });
    });
    progress.finish();
    write_irradiance_csv(o->out, pts, res);
    std::printf("wrote %s (%zu points, %s)\n", o->out.c_str(), pts.size(), o->method.c_str());
    return 0;
  });
}

// ---- backprojection ---------------------------------------------------------------------------
void add_backprojection(CommandLine& cli) {
  auto* sub = cli.app().add_subcommand("backprojection",
                                       "the backprojection instance at a point: the visible part of each emitter");
  struct Opts {
    std::string spec, point, normal;
    bool json = false;
  };
  auto o = std::make_shared<Opts>();
  sub->add_option("SCENE", o->spec, "scene: FILE.json, FILE.obj or builtin:NAME")->required();
  sub->add_option("--point", o->point, "X,Y,Z")->required();
  sub->add_option("--normal", o->normal,
                  "NX,NY,NZ of the receiving surface for the irradiance (default: facing each emitter)");
  sub->add_flag("--json", o->json, "print JSON instead of text");
  cli.add(sub, [o] {
    const Scene scene = load_and_warn(o->spec);
    const Vec3 p = parse_point(o->point, "--point");
    Vec3 n_given = Vec3::Zero();
    if (!o->normal.empty()) {
      n_given = parse_point(o->normal, "--normal");
      if (!(n_given.norm() > 0)) throw InputError("--normal: zero vector");
      n_given.normalize();
    }
    const RayTracer tracer(scene);
    const ExplicitBackprojector bp(scene, tracer);
    nlohmann::json all = nlohmann::json::array();
    for (EmitterId k = 0; k < EmitterId(scene.emitters.size()); ++k) {
      const Emitter& em = scene.emitters[k];
      const Vec3 n = o->normal.empty() ? Vec3(-em.normal) : n_given;
      const BackprojectionInstance inst = bp.compute(k, p);
      const RGB e = irradiance(inst, em, p, n);
      if (o->json) {
        nlohmann::json j = to_json(inst);
        j["emitter_name"] = em.name;
        j["point"] = {p.x(), p.y(), p.z()};
        j["normal"] = {n.x(), n.y(), n.z()};
        j["irradiance"] = {e[0], e[1], e[2]};
        j["visible"] = inst.empty() ? "none" : (inst.full(em) ? "all" : "part");
        all.push_back(j);
      } else {
        std::printf("%s", describe(inst, scene).c_str());
        std::printf("irradiance at (%g %g %g), normal (%g %g %g): %.9g %.9g %.9g\n\n", p.x(), p.y(), p.z(), n.x(),
                    n.y(), n.z(), e[0], e[1], e[2]);
      }
    }
    if (o->json) std::printf("%s\n", all.dump(2).c_str());
    return 0;
  });
}

// ---- compare ----------------------------------------------------------------------------------
void add_compare(CommandLine& cli) {
  auto* sub =
      cli.app().add_subcommand("compare", "RMSE and mean difference between two EXR images (e.g. mc against explicit)");
  struct Opts {
    std::string a, b, scene, camera;
    int downsample = 1;
  };
  auto o = std::make_shared<Opts>();
  sub->add_option("TEST", o->a, "image to judge (.exr)")->required();
  sub->add_option("REFERENCE", o->b, "reference image (.exr)")->required();
  sub->add_option("--exclude-emitters", o->scene,
                  "SCENE: leave out the pixels that may see one of its emitters, and their neighbours");
  sub->add_option("--camera", o->camera, "with --exclude-emitters: the camera (default: the scene's first)");
  sub->add_option("--downsample", o->downsample, "average the reference over K x K blocks first (box filter)")
      ->check(CLI::PositiveNumber);
  cli.add(sub, [o] {
    const Image a = read_exr(o->a);
    Image b = read_exr(o->b);
    if (o->downsample > 1) b = box_downsample(b, o->downsample);
    if (a.width() != b.width() || a.height() != b.height()) throw InputError(o->a + ": size differs from " + o->b);
    std::vector<bool> mask;
    if (!o->scene.empty()) {
      const Scene scene = load_and_warn(o->scene);
      const Camera* cam = o->camera.empty() ? &scene.cameras.front() : scene.camera(o->camera);
      if (!cam) throw InputError(scene.source + ": no camera named '" + o->camera + "'");
      mask = emitter_pixel_mask(scene, *cam, a.width(), a.height(), 1);
    }
    const ImageDifference d = compare_images(a, b, mask.empty() ? nullptr : &mask);
    std::printf("%s\n", nlohmann::json({{"test", o->a},
                                        {"reference", o->b},
                                        {"rmse", d.rmse},
                                        {"relative_rmse", d.relative_rmse},
                                        {"max_abs_diff", d.max_abs_diff},
                                        {"mean_test", d.mean_test},
                                        {"mean_reference", d.mean_reference},
                                        {"pixels", d.pixels}})
                            .dump()
                            .c_str());
    return 0;
  });
}

}  // namespace

CommandLine::CommandLine() : app_("penumbra: exact soft shadows from polygonal area lights (Drettakis & Fiume 1994)") {
  app_.require_subcommand(1);
  add_scenes(*this);
  add_info(*this);
  add_render(*this);
  add_irradiance(*this);
  add_backprojection(*this);
  add_compare(*this);
  add_mesh_command(*this);
  add_verify_command(*this);
  add_bake_command(*this);
  add_animate_command(*this);
}

int CommandLine::run(int argc, char** argv) {
  try {
    app_.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) { return app_.exit(e); } catch (const CLI::ParseError& e) {
    std::fprintf(stderr, "penumbra: %s (see penumbra --help)\n", e.what());
    return 2;
  }
  try {
    for (const Command& c : commands_)
      if (c.app->parsed()) return c.run();
    throw InputError("no command given (see penumbra --help)");
  } catch (const InputError& e) {
    std::fprintf(stderr, "penumbra: error: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "penumbra: internal error: %s\n", e.what());
    return 1;
  }
}

}  // namespace penumbra::cli

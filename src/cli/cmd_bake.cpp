// `penumbra bake`: the paper's second rendering path (§5.2, Fig. 10c–d) as a file anyone can
// open: the mesh's interpolants subdivided into Gouraud triangles with per-vertex outgoing
// radiance, written as glTF 2.0 (io/gltf.h), optionally wrapped in a self-contained HTML viewer
// (io/html_viewer.h). --stats measures the baked colours against the exact irradiance (the
// explicit backprojection) at random points of every receiving polygon side.
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <cmath>
#include <cstdio>
#include <memory>
#include <utility>
#include <vector>

#include "accel/ray_tracer.h"
#include "cli/cli_util.h"
#include "cli/commands.h"
#include "events/discontinuity_mesh.h"
#include "interp/bake.h"
#include "io/gltf.h"
#include "io/html_viewer.h"
#include "io/image.h"
#include "io/output_file.h"
#include "render/interp_estimator.h"
#include "render/mesh_estimator.h"
#include "render/renderer.h"
#include "scene/error.h"
#include "util/random.h"

namespace penumbra::cli {
namespace {

struct BakeError {
  double max = 0, rms = 0, mean_exact = 0;
  long points = 0;
};

// K random points per baked polygon side that receives light (uniform by area over its baked
// triangles): the baked colour against rho/pi times the explicit irradiance there.
BakeError measure(const Scene& scene, const RayTracer& tracer, const BakedScene& baked, int k, int threads) {
  const auto exact = make_estimator("explicit", scene, tracer, 1);
  struct Sample {
    const BakedMesh* m;
    size_t t;
    Vec3 p, n;
    PolygonId poly;
  };
  std::vector<Sample> samples;
  for (const BakedMesh& m : baked.meshes) {
    // Triangles grouped by (polygon, side), in order.
    for (size_t t0 = 0; t0 < m.triangles();) {
      size_t t1 = t0;
      while (t1 < m.triangles() && m.polygon[t1] == m.polygon[t0] && m.side[t1] == m.side[t0]) ++t1;
      const PolygonId p = m.polygon[t0];
      const Vec3 n = double(m.side[t0]) * scene.polygons[p].normal;
      bool lit = false;
      for (EmitterId e = 0; e < EmitterId(scene.emitters.size()) && !lit; ++e) {
        Vec3 rn;
        lit = receives_from(scene, p, e, 0, &rn) && rn.dot(n) > 0;
      }
      if (lit) {
        std::vector<double> cdf;
        double total = 0;
        auto vtx = [&](size_t t, int c) {
          const auto& q = m.positions[m.indices[3 * t + c]];
          return Vec3(q[0], q[1], q[2]);
        };
        for (size_t t = t0; t < t1; ++t)
          cdf.push_back(total += 0.5 * (vtx(t, 1) - vtx(t, 0)).cross(vtx(t, 2) - vtx(t, 0)).norm());
        Pcg32 rng(7, uint64_t(p) * 2 + (m.side[t0] < 0));
        for (int s = 0; s < k && total > 0; ++s) {
          const double u = rng.uniform() * total;
          const size_t t = t0 + size_t(std::lower_bound(cdf.begin(), cdf.end(), u) - cdf.begin());
          double a = rng.uniform(), b = rng.uniform();
          if (a + b > 1) a = 1 - a, b = 1 - b;
          const size_t tt = std::min(t, t1 - 1);
          Vec3 P = vtx(tt, 0) + a * (vtx(tt, 1) - vtx(tt, 0)) + b * (vtx(tt, 2) - vtx(tt, 0));
          // Back onto the polygon's plane: float vertices lie up to 1e-7 off it, inside a blocker.
          const Polygon& pg = scene.polygons[p];
          P -= (pg.normal.dot(P) - pg.offset) * pg.normal;
          samples.push_back({&m, tt, P, n, p});
        }
      }
      t0 = t1;
    }
  }
  std::vector<double> err(samples.size()), ref(samples.size());
  tbb::task_arena arena(threads > 0 ? threads : tbb::task_arena::automatic);
  arena.execute([&] {
    tbb::parallel_for(size_t(0), samples.size(), [&](size_t i) {
      const Sample& s = samples[i];
      Pcg32 rng(1, i);
      EstimatorCounters c;
      const RGB rho = scene.objects[scene.polygons[s.poly].object].reflectance;
      const RGB want = rho * exact->estimate({s.p, s.n, s.poly}, rng, c).value / M_PI;
      err[i] = (baked_value(*s.m, s.t, s.p) - want).abs().maxCoeff();
      ref[i] = want.mean();
    });
  });
  BakeError e;
  e.points = long(samples.size());
  for (size_t i = 0; i < samples.size(); ++i)
    e.max = std::max(e.max, err[i]), e.rms += err[i] * err[i], e.mean_exact += ref[i];
  if (e.points) e.rms = std::sqrt(e.rms / double(e.points)), e.mean_exact /= double(e.points);
  return e;
}

}  // namespace

void add_bake_command(CommandLine& cli) {
  auto* sub = cli.app().add_subcommand(
      "bake", "bake the mesh's interpolants into Gouraud triangles: glTF 2.0 (+ an HTML viewer)");
  struct Opts {
    std::string spec, out, html, stats, bp = "incremental";
    BakeOptions bake;
    InterpolantOptions interp;
    int width = 512, height = 512, stats_points = 16, spp = kImageSpp;
    double exposure = 0;
  };
  auto o = std::make_shared<Opts>();
  sub->add_option("SCENE", o->spec, "scene: FILE.json, FILE.obj or builtin:NAME")->required();
  sub->add_option("-o,--output", o->out, "output .glb (binary) or .gltf (JSON, buffer embedded)")->required();
  sub->add_option("--max-error", o->bake.max_error,
                  "split triangles until the interpolant is within this of its linear interpolation (relative to each "
                  "receiving side's peak radiance)")
      ->check(CLI::PositiveNumber);
  sub->add_option("--tolerance", o->interp.tolerance,
                  "interpolant error at check points, relative to each receiver's peak")
      ->check(CLI::PositiveNumber);
  sub->add_option("--backprojection", o->bp, "how the faces' backprojections are computed (incremental or explicit)")
      ->check(CLI::IsMember({"incremental", "explicit"}));
  sub->add_option("--html", o->html, "also write a self-contained HTML viewer (the .glb embedded)");
  sub->add_option("--width", o->width, "viewer: first-frame width the exposure is computed for")
      ->check(CLI::Range(1, 65536));
  sub->add_option("--height", o->height, "viewer: first-frame height")->check(CLI::Range(1, 65536));
  sub->add_option("--exposure", o->exposure, "viewer: scale before the sRGB curve (default: as render -o X.png)");
  sub->add_option("--spp", o->spp, "viewer: samples per pixel of the image the exposure is computed from (as render's)")
      ->check(CLI::Range(1, 1 << 24));
  sub->add_option("--threads", o->interp.threads, "worker threads (0: all cores)")->check(CLI::NonNegativeNumber);
  sub->add_option("--stats", o->stats,
                  "write triangles, timings and the baked colours' error against the exact irradiance");
  sub->add_option("--stats-points", o->stats_points, "--stats: random points per receiving polygon side")
      ->check(CLI::PositiveNumber);
  cli.add(sub, [o] {
    const auto t0 = Clock::now();
    check_gltf_path(o->out);
    check_output_path(o->out);
    if (!o->html.empty()) check_output_path(o->html);
    if (!o->stats.empty()) check_output_path(o->stats);
    const std::string bundle = o->html.empty() ? "" : viewer_bundle_path();  // fail before the work
    o->bake.threads = o->interp.threads;
    const Scene scene = load_and_warn(o->spec);
    const RayTracer tracer(scene);
    InterpForRendering ir;
    ir.build(scene, tracer, parse_bp_method(o->bp), o->interp);
    const auto t_bake = Clock::now();
    BakeStats bs;
    BakedScene baked = bake(scene, ir.interpolants, o->bake, &bs);
    const double bake_s = seconds_since(t_bake);
    // The exposure `render -o X.png` picks: auto_exposure of the first camera's image at W x H
    // with render's samples per pixel (the image's 99th-percentile luminance moves with
    // anti-aliasing). Rendered with the mesh the interpolants were built from, which is the
    // exact method's image (adaptive sampling keeps it cheap); the viewer draws the same.
    double exposure = o->exposure;
    if (!(exposure > 0)) {
      RenderOptions ro;
      ro.width = o->width, ro.height = o->height, ro.threads = o->interp.threads, ro.spp = o->spp;
      const auto exact = make_mesh_estimator(scene, ir.mesh.dm, ir.mesh.bps);
      exposure = auto_exposure(render(scene, tracer, exact.get(), ro, nullptr));
    }
    baked.exposure = exposure;
    const double total = seconds_since(t0);
    // Every output is made before any is written, then all are written whole or none.
    std::vector<std::pair<std::string, std::string>> files{{o->out, to_gltf(baked, gltf_is_binary(o->out))}};
    if (!o->html.empty()) files.emplace_back(o->html, viewer_html(scene.source, to_gltf(baked, true), bundle));
    if (!o->stats.empty()) {
      const BakeError e = measure(scene, tracer, baked, o->stats_points, o->interp.threads);
      const InterpolantStats& is = ir.stats;
      nlohmann::json degrees = nlohmann::json::object();
      for (const auto& [d, n] : is.tensor_degrees) degrees[std::to_string(d)] = n;
      const nlohmann::json j{
          {"scene", scene.source},
          {"max_error", o->bake.max_error},
          {"tolerance", o->interp.tolerance},
          {"triangles", bs.triangles},
          {"lit_triangles", bs.lit_triangles},
          {"domain_triangles", bs.domain_triangles},
          {"vertices", bs.vertices},
          {"tensor_domains", is.tensor_domains},
          {"tensor_degrees", degrees},
          {"quadratic_triangles", is.quadratic_triangles},
          {"penumbral_groups", is.penumbral_groups},
          {"mesh_s", ir.mesh.mesh_s},
          {"bp_s", ir.mesh.bp_stats.time_s},
          {"interp_s", is.time_s},
          {"bake_s", bake_s},
          {"interp_and_bake_s", is.time_s + bake_s},
          {"time_s", total},
          {"threads", o->interp.threads > 0 ? o->interp.threads : tbb::this_task_arena::max_concurrency()},
          {"exposure", exposure},
          {"exposure_spp", o->spp},
          {"radiance_scale", baked.radiance_scale},
          {"error_points", e.points},
          {"error_max", e.max},
          {"error_rms", e.rms},
          {"error_mean_exact", e.mean_exact},
          {"error_relative_rms", e.mean_exact > 0 ? e.rms / e.mean_exact : 0.0}};
      files.emplace_back(o->stats, j.dump(2) + "\n");
    }
    write_output_texts(files);
    std::printf("wrote %s (%ld triangles, %.2f s bake, %.2f s total)%s%s\n", o->out.c_str(), bs.triangles, bake_s,
                total, o->html.empty() ? "" : " and ", o->html.c_str());
    return 0;
  });
}

}  // namespace penumbra::cli

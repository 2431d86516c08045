// `penumbra verify`: the completeness verifier (backprojection/verifier.h) on a scene's
// discontinuity mesh — faces checked, faces complete, worst relative irradiance error, the
// incomplete faces and the complete ones over the tolerance. Exit 0 only when every face is
// complete and the worst error is within the tolerance (always with --report-only); 1
// otherwise; 2 for bad input. `--grid N` also checks an N x N grid of points per receiver
// (those inside its faces) and counts the wrong ones.
#include <cstdio>
#include <memory>

#include "accel/ray_tracer.h"
#include "backprojection/classify.h"
#include "backprojection/verifier.h"
#include "cli/cli_util.h"
#include "cli/commands.h"
#include "io/mesh_json.h"
#include "io/output_file.h"
#include "scene/error.h"
#include "util/progress.h"

namespace penumbra::cli {

void add_verify_command(CommandLine& cli) {
  auto* sub =
      cli.app().add_subcommand("verify", "check every mesh face's backprojection against the explicit one at K points");
  struct Opts {
    std::string spec, json, bp = "incremental", events = "all";
    int k = 4, threads = 0, show = 10, grid = 0, polygon = -1;
    uint64_t seed = 1;
    bool report_only = false;
    double tol = 1e-6;
  };
  auto o = std::make_shared<Opts>();
  sub->add_option("SCENE", o->spec, "scene: FILE.json, FILE.obj or builtin:NAME")->required();
  sub->add_option("--points-per-face", o->k, "points checked per face (the interior point, then random ones)")
      ->check(CLI::PositiveNumber);
  sub->add_option("--grid", o->grid,
                  "also check the centres of an N x N grid over each receiver (each against its face's lists)")
      ->check(CLI::PositiveNumber);
  sub->add_option("--polygon", o->polygon, "check only the receivers of this polygon id")
      ->check(CLI::NonNegativeNumber);
  sub->add_option("--backprojection", o->bp, "how the faces' backprojections are computed: incremental or explicit")
      ->check(CLI::IsMember({"incremental", "explicit"}));
  sub->add_option("--events", o->events, kEventsHelp);
  sub->add_option("--tolerance", o->tol, "worst relative irradiance error allowed")->check(CLI::PositiveNumber);
  sub->add_option("--seed", o->seed, "random points' seed");
  sub->add_option("--threads", o->threads, "worker threads (0: all cores)")->check(CLI::NonNegativeNumber);
  sub->add_option("--show", o->show, "incomplete faces listed on stdout (all go to --json)")
      ->check(CLI::NonNegativeNumber);
  sub->add_option("--json", o->json, "write the full report as JSON");
  sub->add_flag("--report-only", o->report_only, "always exit 0");
  cli.add(sub, [o] {
    const auto t0 = Clock::now();
    const Scene scene = load_and_warn(o->spec);
    if (o->polygon >= int(scene.polygons.size()))
      throw InputError("--polygon: " + std::to_string(o->polygon) + " (the scene has " +
                       std::to_string(scene.polygons.size()) + " polygons)");
    const RayTracer tracer(scene);
    if (!o->json.empty()) check_output_path(o->json);  // fail before meshing, not after
    MeshingOptions mo;
    parse_events(o->events, mo);
    mo.threads = o->threads;
    mo.progress = Progress::stderr_is_terminal();
    MeshingStats ms;
    DiscontinuityMesh dm = build_discontinuity_mesh(scene, mo, &ms);
    BackprojectionStats bst;
    const MeshBackprojections bps = compute_backprojections(dm, tracer, parse_bp_method(o->bp), o->threads, &bst);
    VerifyOptions vo;
    vo.points_per_face = o->k, vo.seed = o->seed, vo.threads = o->threads, vo.tolerance = o->tol, vo.grid = o->grid,
    vo.polygon = o->polygon;
    const VerifyReport r = verify_backprojections(dm, bps, tracer, vo);
    std::printf(
        "%s: %ld faces checked (%ld points), %ld complete (%.2f%%), worst relative error %.3g (tolerance %.3g); "
        "backprojection %s, %ld fallbacks; %.2f s\n",
        scene.source.c_str(), r.faces_checked, r.points, r.faces_complete,
        r.faces_checked ? 100.0 * double(r.faces_complete) / double(r.faces_checked) : 100.0, r.worst_relative_error,
        r.tolerance, bst.method.c_str(), bst.fallbacks, seconds_since(t0));
    if (r.grid > 0)
      std::printf("  grid %dx%d per receiver: %ld points, %ld wrong in %zu faces, worst relative error %.3g\n", r.grid,
                  r.grid, r.grid_points, r.grid_wrong_points, r.grid_wrong.size(), r.grid_worst_relative_error);
    if (r.rounding_floor_points)
      std::printf(
          "  %ld points on Eq. 1's rounding floor (there the tolerance x |E| is below %g rounding scales, finer than "
          "double Eq. 1 resolves: judged on %g scales)\n",
          r.rounding_floor_points, kEq1RoundingUnits, kEq1RoundingUnits);
    if (r.locate_disagreements)
      std::printf("  warning: point location disagreed with the face boundaries at %ld random points (not used)\n",
                  r.locate_disagreements);
    int shown = 0;
    for (const IncompleteFace& f : r.incomplete) {
      if (shown++ >= o->show) {
        std::printf("  ... %zu incomplete faces in all\n", r.incomplete.size());
        break;
      }
      std::printf(
          "  incomplete: receiver %d (%s) emitter %d face %d (%s): %d/%d points differ, likely missing: %s\n"
          "    stored:   %s\n    explicit: %s\n",
          f.polygon, scene.objects[scene.polygons[f.polygon].object].name.c_str(), f.emitter, f.face,
          face_class_name(f.cls), f.bad_points, f.points, f.likely_missing.c_str(), f.stored.c_str(),
          f.expected.c_str());
    }
    shown = 0;
    for (const IncompleteFace& f : r.inaccurate) {
      if (shown++ >= o->show) {
        std::printf("  ... %zu complete faces over the tolerance in all\n", r.inaccurate.size());
        break;
      }
      std::printf(
          "  complete, relative error %.3g over the tolerance (its lists' Eq. 1, not a missing event): receiver %d "
          "(%s) emitter %d face %d (%s) at (%.9g, %.9g, %.9g)\n",
          f.worst_relative_error, f.polygon, scene.objects[scene.polygons[f.polygon].object].name.c_str(), f.emitter,
          f.face, face_class_name(f.cls), f.point.x(), f.point.y(), f.point.z());
    }
    shown = 0;
    for (const GridWrongFace& g : r.grid_wrong) {
      if (shown++ >= o->show) {
        std::printf("  ... %zu faces with wrong grid points in all\n", r.grid_wrong.size());
        break;
      }
      std::printf(
          "  grid: receiver %d (%s) emitter %d face %d: %d/%d grid points differ (worst %.3g) at %.9g,%.9g,%.9g\n"
          "    stored:   %s\n    explicit: %s\n",
          g.polygon, scene.objects[scene.polygons[g.polygon].object].name.c_str(), g.emitter, g.face, g.wrong_points,
          g.points, g.worst_relative_error, g.point.x(), g.point.y(), g.point.z(), g.stored.c_str(),
          g.expected.c_str());
    }
    if (!o->json.empty()) {
      nlohmann::json j = r.to_json();
      j["scene"] = scene.source;
      j["bp_method"] = bst.method;
      j["bp_fallbacks"] = bst.fallbacks;
      j["points_per_face"] = o->k;
      write_json_file(j, o->json);
    }
    std::printf("%s\n", r.pass() ? "PASS" : "FAIL");
    return r.pass() || o->report_only ? 0 : 1;
  });
}

}  // namespace penumbra::cli

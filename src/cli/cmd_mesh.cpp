// `penumbra mesh`: the complete discontinuity mesh of every receiver for every emitter
// (paper §3), with the paper's Table 1 statistics, SVGs of the receivers' meshes and the mesh
// as JSON (docs/MESH_FORMAT.md).
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <sstream>

#include "accel/ray_tracer.h"
#include "backprojection/classify.h"
#include "backprojection/incremental.h"
#include "cli/cli_util.h"
#include "cli/commands.h"
#include "events/discontinuity_mesh.h"
#include "io/mesh_json.h"
#include "io/output_file.h"
#include "mesh/svg.h"
#include "scene/error.h"
#include "util/progress.h"

namespace penumbra::cli {

void add_mesh_command(CommandLine& cli) {
  auto* sub = cli.app().add_subcommand(
      "mesh", "compute the complete discontinuity mesh of every receiver (D0, EV, E_eEE and EEE events) and its backprojections");
  struct Opts {
    std::string spec, events = "all", stats, svg, out, bp = "incremental";
    bool no_grid = false;
    int threads = 0;
  };
  auto o = std::make_shared<Opts>();
  sub->add_option("SCENE", o->spec, "scene: FILE.json, FILE.obj or builtin:NAME")->required();
  sub->add_flag("--no-grid", o->no_grid, "test every polygon against every wedge instead of using the voxel grid");
  sub->add_option("--events", o->events, kEventsHelp);
  sub->add_option("--backprojection", o->bp,
                  "backprojection of every face after meshing: incremental (§4.1), explicit, none")
      ->check(CLI::IsMember({"incremental", "explicit", "none"}));
  sub->add_option("--threads", o->threads, "worker threads (0: all cores)")->check(CLI::NonNegativeNumber);
  sub->add_option("--stats", o->stats, "write the paper's Table 1 statistics and timings as JSON");
  sub->add_option("--svg", o->svg, "write one SVG per receiver with a non-trivial mesh into this directory");
  sub->add_option("-o,--output", o->out, "write the mesh as JSON (docs/MESH_FORMAT.md)");
  cli.add(sub, [o] {
    const auto t0 = Clock::now();
    MeshingOptions mo;
    mo.use_grid = !o->no_grid;
    mo.threads = o->threads;
    mo.progress = Progress::stderr_is_terminal();
    parse_events(o->events, mo);
    for (const std::string* p : {&o->out, &o->stats})  // fail before meshing, not after
      if (!p->empty()) check_output_path(*p);
    const Scene scene = load_and_warn(o->spec);
    const RayTracer tracer(scene);
    MeshingStats st;
    DiscontinuityMesh dm = build_discontinuity_mesh(scene, mo, &st);
    BackprojectionStats bst;
    const MeshBackprojections bps = compute_backprojections(dm, tracer, parse_bp_method(o->bp), o->threads, &bst);
    auto bp_json = [&](nlohmann::json& j, bool timings) {
      j["bp_method"] = bst.method;
      if (timings) j["bp_time_s"] = bst.time_s;
      j["bp_fallbacks"] = bst.fallbacks;
      j["bp"] = {{"faces", bst.faces},
                 {"explicit_faces", bst.explicit_faces},
                 {"crossings", bst.crossings},
                 {"multi_generator_crossings", bst.multi_generator},
                 {"seeded_light_umbra", bst.seeded},
                 {"explicit_starts", bst.explicit_starts},
                 {"probe_rejections", bst.probe_rejections},
                 {"umbra_certified", bst.umbra_certified},
                 {"fallback_reasons",
                  {{"d0", bst.fallback_d0},
                   {"no_rule", bst.fallback_no_rule},
                   {"check", bst.fallback_check},
                   {"multi", bst.fallback_multi}}},
                 {"distinct_backprojections", bst.distinct},
                 {"stored_elements", bst.stored_elements}};
      if (timings) j["bp"]["classify_time_s"] = bst.time_classify_s;
      // The classes are read from the backprojections (none without them).
      j["faces"] = {{"light", bst.faces_light}, {"penumbra", bst.faces_penumbra}, {"umbra", bst.faces_umbra}};
      j["penumbral_groups"] = bst.penumbral_groups;
    };
    if (!o->svg.empty()) {
      std::error_code ec;
      std::filesystem::create_directories(o->svg, ec);
      if (ec) throw InputError(o->svg + ": cannot create directory (" + ec.message() + ")");
      int written = 0;
      for (const ReceiverRecord& r : dm.receivers()) {
        if (r.mesh->num_faces() <= 2) continue;  // the outline only
        const std::string path =
            o->svg + "/receiver-" + std::to_string(r.polygon) + "-emitter-" + std::to_string(r.emitter) + ".svg";
        write_output_text(path, mesh_to_svg(*r.mesh));
        ++written;
      }
      std::printf("wrote %d SVG files to %s\n", written, o->svg.c_str());
    }
    if (!o->out.empty()) {
      nlohmann::json j = mesh_to_json(dm, &bps);
      j["stats"] = stats_to_json(st, false);  // no timings: the same input gives the same file
      bp_json(j["stats"], false);
      write_json_file(j, o->out);
      std::printf("wrote %s\n", o->out.c_str());
    }
    if (!o->stats.empty()) {
      nlohmann::json j = stats_to_json(st);
      j["scene"] = scene.source;
      j["command_time_s"] = seconds_since(t0);
      bp_json(j, true);
      write_json_file(j, o->stats);
    }
    std::printf(
        "%s: n=%ld polygons, %ld receivers, s=%ld faces (%ld light, %ld penumbra, %ld umbra), %ld penumbral groups, "
        "m=%.2f (max %ld), l=%.2f, p=%.2f, %.3f s; backprojection %s %.3f s (%ld fallbacks)\n",
        scene.source.c_str(), st.n, st.receivers, st.s, bst.faces_light, bst.faces_penumbra, bst.faces_umbra,
        bst.penumbral_groups, st.m_avg, st.m_max, st.l_avg, st.p_avg, st.time_s, bst.method.c_str(), bst.time_s,
        bst.fallbacks);
    return 0;
  });
}

}  // namespace penumbra::cli

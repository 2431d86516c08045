#include "cli/cli_util.h"

#include <cstdio>
#include <fstream>
#include <sstream>
#include <vector>

#include "events/discontinuity_mesh.h"
#include "io/output_file.h"
#include "io/scene_loader.h"
#include "scene/error.h"

namespace penumbra::cli {

Scene load_and_warn(const std::string& spec) {
  Scene scene = load_scene(spec);
  for (const std::string& w : scene.warnings) std::fprintf(stderr, "penumbra: warning: %s\n", w.c_str());
  return scene;
}

void write_json_file(const nlohmann::json& j, const std::string& path) { write_output_text(path, j.dump(2) + "\n"); }

Vec3 parse_point(const std::string& text, const std::string& option) {
  std::stringstream ss(text);
  std::string part;
  std::vector<double> v;
  while (std::getline(ss, part, ',')) {
    try {
      size_t used = 0;
      v.push_back(std::stod(part, &used));
      if (used != part.size()) throw std::invalid_argument(part);
    } catch (const std::exception&) { throw InputError(option + ": '" + text + "' is not X,Y,Z"); }
  }
  if (v.size() != 3 || !finite(Vec3(v[0], v[1], v[2])))
    throw InputError(option + ": '" + text + "' is not three finite numbers X,Y,Z");
  return {v[0], v[1], v[2]};
}

void parse_events(const std::string& list, MeshingOptions& mo) {
  mo.d0 = mo.emitter_ev = mo.nonemitter_ev = mo.eeee = mo.eee = false;
  std::stringstream ss(list);
  for (std::string item; std::getline(ss, item, ',');) {
    if (item == "d0")
      mo.d0 = true;
    else if (item == "emitter-ev")
      mo.emitter_ev = true;
    else if (item == "nonemitter-ev")
      mo.nonemitter_ev = true;
    else if (item == "eeee")
      mo.eeee = true;
    else if (item == "eee")
      mo.eee = true;
    else if (item == "all")
      mo.d0 = mo.emitter_ev = mo.nonemitter_ev = mo.eeee = mo.eee = true;
    else
      throw InputError("--events: unknown event type '" + item +
                       "' (known: d0, emitter-ev, nonemitter-ev, eeee, eee, all)");
  }
}

}  // namespace penumbra::cli

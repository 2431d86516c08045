// Small helpers shared by the CLI's command files.
#pragma once
#include <nlohmann/json.hpp>

#include <chrono>
#include <string>

#include "geometry/vec.h"
#include "scene/scene.h"

namespace penumbra {
struct MeshingOptions;
}

namespace penumbra::cli {

using Clock = std::chrono::steady_clock;
inline double seconds_since(Clock::time_point t0) { return std::chrono::duration<double>(Clock::now() - t0).count(); }

// Loads SCENE and prints its warnings on stderr.
Scene load_and_warn(const std::string& spec);
// Writes pretty JSON; InputError naming the path when it cannot.
void write_json_file(const nlohmann::json& j, const std::string& path);
// "X,Y,Z" -> point; InputError naming `option` when malformed or not finite.
Vec3 parse_point(const std::string& text, const std::string& option);

// --events: "d0,emitter-ev,nonemitter-ev" or "all" sets the event types meshing computes;
// InputError on an unknown name.
void parse_events(const std::string& list, MeshingOptions& mo);
inline constexpr const char* kEventsHelp =
    "comma-separated event types to compute: d0, emitter-ev, nonemitter-ev, eeee (E_eEE), eee (non-emitter EEE), all";

}  // namespace penumbra::cli

#include "render/animation.h"

#include <cctype>
#include <chrono>
#include <cmath>
#include <ctime>
#include <sstream>

#include "render/estimator.h"
#include "scene/builder.h"
#include "scene/error.h"

namespace penumbra {
namespace {

using Clock = std::chrono::steady_clock;
double since(Clock::time_point t) { return std::chrono::duration<double>(Clock::now() - t).count(); }

}  // namespace

Vec3 LightPath::offset(int frame, int frames) const {
  if (keys.empty()) return Vec3::Zero();
  if (keys.size() == 1 || frames <= 1) return keys.front();
  // Parameter u = i / (N - 1) over the K - 1 segments; the ends are the keys themselves.
  const double u = double(frame) / double(frames - 1) * double(keys.size() - 1);
  const size_t j = std::min(size_t(std::floor(u)), keys.size() - 2);
  const double f = u - double(j);
  if (f == 0) return keys[j];
  if (f == 1) return keys[j + 1];
  return (1 - f) * keys[j] + f * keys[j + 1];
}

LightPath parse_light_path(const std::string& text) {
  LightPath path;
  if (text.empty()) throw InputError("--path: empty (expected X,Y,Z[;X,Y,Z...])");
  std::stringstream ss(text);
  std::string key;
  int i = 0;
  while (std::getline(ss, key, ';')) {
    std::stringstream ks(key);
    std::string part;
    std::vector<double> v;
    while (std::getline(ks, part, ',')) {
      size_t used = 0;
      double x = NAN;
      try {
        x = std::stod(part, &used);
      } catch (const std::exception&) { used = 0; }
      // stod skips leading blanks; trailing characters make the number invalid.
      if (used == 0 || part.find_first_not_of(" \t", used) != std::string::npos || !std::isfinite(x))
        throw InputError("--path: keyframe " + std::to_string(i) + " '" + key + "': '" + part +
                         "' is not a finite number");
      v.push_back(x);
    }
    if (v.size() != 3 || (!key.empty() && key.back() == ','))
      throw InputError("--path: keyframe " + std::to_string(i) + " '" + key + "' is not three numbers X,Y,Z");
    path.keys.emplace_back(v[0], v[1], v[2]);
    ++i;
  }
  if (!text.empty() && text.back() == ';') throw InputError("--path: empty keyframe after the last ';'");
  return path;
}

FramePattern::FramePattern(const std::string& pattern) {
  const auto bad = [&](const std::string& why) {
    return InputError("-o: '" + pattern + "' " + why + " (expected one frame number such as DIR/frame-%04d.png)");
  };
  const size_t p = pattern.find('%');
  if (p == std::string::npos) throw bad("has no %d for the frame number");
  size_t q = p + 1;
  if (q < pattern.size() && pattern[q] == '0') zero_ = true, ++q;
  const size_t digits = q;
  while (q < pattern.size() && std::isdigit(static_cast<unsigned char>(pattern[q]))) ++q;
  if (q - digits > 2) throw bad("has a frame-number width over 99");
  if (q > digits) width_ = std::stoi(pattern.substr(digits, q - digits));
  if (q >= pattern.size() || pattern[q] != 'd') throw bad("has a '%' that is not %d, %Nd or %0Nd");
  prefix_ = pattern.substr(0, p);
  suffix_ = pattern.substr(q + 1);
  if (suffix_.find('%') != std::string::npos) throw bad("has more than one '%'");
}

std::string FramePattern::path(int frame) const {
  std::string num = std::to_string(frame);
  if (int(num.size()) < width_) num.insert(0, size_t(width_) - num.size(), zero_ ? '0' : ' ');
  return prefix_ + num + suffix_;
}

EmitterId find_emitter(const Scene& scene, const std::string& spec) {
  for (EmitterId k = 0; k < EmitterId(scene.emitters.size()); ++k)
    if (scene.emitters[k].name == spec) return k;
  if (!spec.empty() && spec.find_first_not_of("0123456789") == std::string::npos && spec.size() < 10) {
    const long k = std::stol(spec);
    if (k < long(scene.emitters.size())) return EmitterId(k);
  }
  std::string known;
  for (size_t k = 0; k < scene.emitters.size(); ++k)
    known += (k ? ", " : "") + std::to_string(k) + " '" + scene.emitters[k].name + "'";
  throw InputError(scene.source + ": no emitter '" + spec + "' (emitters: " + known + ")");
}

Animation::Animation(const Scene& scene, const AnimationOptions& o) : scene_(scene), options_(o) {
  const std::string& m = o.render.method;
  if (m != "mesh" && m != "explicit" && m != "mc")
    throw InputError("animate: unknown method '" + m + "' (mesh, explicit or mc)");
  if (o.emitter < 0 || o.emitter >= EmitterId(scene.emitters.size()))
    throw InputError("animate: no emitter " + std::to_string(o.emitter));
  if (o.frames < 1) throw InputError("--frames: must be at least 1");
  if (o.path.keys.empty()) throw InputError("--path: no keyframes");
  // The primary hits of every sample are kept (56 bytes each, the filter's band included).
  const int band = 2 * (o.render.filter.reach() + 1);
  const int w = o.render.crop.width > 0 ? o.render.crop.width : o.render.width;
  const int h = o.render.crop.height > 0 ? o.render.crop.height : o.render.height;
  const double bytes = double(w + band) * double(h + band) * double(o.render.spp) * double(sizeof(PrimaryHits::Sample));
  if (bytes > 4.0 * (1 << 30))
    throw InputError("--spp: the primary hits of " + std::to_string(o.render.spp) + " samples per pixel would take " +
                     std::to_string(int(bytes / (1 << 30))) + " GiB (at most 4); use fewer samples or a smaller image");
  auto t = Clock::now();
  tracer_ = std::make_unique<RayTracer>(scene);
  tracer_s_ = since(t);
  if (m == "mesh") {
    t = Clock::now();
    index_ = std::make_unique<MeshingSceneIndex>(scene, MeshingOptions().d0);
    index_s_ = since(t);
  }
  t = Clock::now();
  hits_ = trace_primary_hits(scene, *tracer_, o.render);
  primary_s_ = since(t);
}

Scene Animation::frame_scene(int i) const {
  if (i < 0 || i >= options_.frames) throw std::out_of_range("Animation::frame_scene");
  return with_emitter_translated(scene_, options_.emitter, options_.path.offset(i, options_.frames));
}

std::unique_ptr<IrradianceEstimator> Animation::build_mesh(const Scene& moved, MeshForRendering& mesh) const {
  return mesh.build(moved, *tracer_, options_.backprojection, options_.render.threads, index_.get());
}

std::shared_ptr<const Animation::UnmovedLights> Animation::unmoved_lights(const Scene& moved, FrameStats& st) const {
  std::lock_guard<std::mutex> lock(unmoved_mutex_);
  const Bounds3 b = moved.bounds();
  if (!unmoved_ || unmoved_->bounds.lo != b.lo || unmoved_->bounds.hi != b.hi) {
    const auto t = Clock::now();
    auto u = std::make_shared<UnmovedLights>();
    u->bounds = b;
    u->scene = moved;
    std::vector<EmitterId> others;
    for (EmitterId k = 0; k < EmitterId(moved.emitters.size()); ++k)
      if (k != options_.emitter) others.push_back(k);
    u->mesh.compute(u->scene, *tracer_, options_.backprojection, options_.render.threads, index_.get(), others);
    unmoved_ = std::move(u);
    st.unmoved_built = true;
    st.unmoved_s = since(t);
  }
  st.unmoved_receivers = unmoved_->mesh.mesh_stats.receivers;
  st.unmoved_faces = unmoved_->mesh.mesh_stats.s;
  return unmoved_;
}

Image Animation::frame(int i, FrameStats* stats) const {
  FrameStats st;
  const auto t_frame = Clock::now();
  const std::clock_t c_frame = std::clock();
  st.offset = options_.path.offset(i, options_.frames);
  auto t = Clock::now();
  const Scene moved = frame_scene(i);
  st.move_s = since(t);
  const RenderOptions& ro = options_.render;
  // The frame goes through the same estimators and pixel loop as `penumbra render`.
  MeshForRendering mesh;
  std::shared_ptr<const UnmovedLights> unmoved;
  std::unique_ptr<IrradianceEstimator> est;
  if (ro.method == "mesh") {
    if (moved.emitters.size() > 1) unmoved = unmoved_lights(moved, st);
    t = Clock::now();
    mesh.compute(moved, *tracer_, options_.backprojection, ro.threads, index_.get(), {options_.emitter});
    std::vector<MeshLayer> layers{mesh.layer()};
    if (unmoved) layers.push_back(unmoved->mesh.layer());
    est = make_mesh_estimator(moved, layers, ro.threads);
    st.mesh = mesh.mesh_stats;
    st.bp = mesh.bp_stats;
    st.wedges_s = st.mesh.time_wedges_s + st.mesh.time_nonemitter_ev_s;
    st.cast_s = st.mesh.time_cast_s, st.insert_s = st.mesh.time_insert_s;
    const EeeCounts& eee = st.mesh.eee;
    st.eee_s = eee.time_eeee_s + eee.time_eee_identify_s + eee.time_cast_s + eee.time_insert_s;
    st.backprojection_s = st.bp.time_s;
    st.receivers_s = std::max(0.0, since(t) - st.wedges_s - st.cast_s - st.insert_s - st.eee_s - st.backprojection_s);
  }
  t = Clock::now();
  if (ro.method != "mesh") est = make_estimator(ro.method, moved, *tracer_, ro.spp);
  Image img = render(moved, *tracer_, est.get(), ro, &st.render, &hits_);
  st.shading_s = since(t);
  st.total_s = since(t_frame);
  st.cpu_s = double(std::clock() - c_frame) / CLOCKS_PER_SEC;
  if (stats) *stats = std::move(st);
  return img;
}

}  // namespace penumbra

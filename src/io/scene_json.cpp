// JSON scene files (docs/SCENES.md). Keys: "objects" (each with "polygons", "box" or
// "obj", optional "transform", "reflectance", "two_sided"), "emitters" ("polygon", optional "holes", "radiance"),
// "cameras" ("eye", "target", "up", "fov_deg"). Every type error names the JSON path of the bad
// value ("objects[2].polygons[0][1]: expected 3 numbers"); unknown keys are warnings.
#include <nlohmann/json.hpp>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include "io/obj_reader.h"
#include "io/scene_loader.h"

namespace penumbra {
namespace {

using nlohmann::json;

struct Reader {
  std::string file;
  SceneBuilder* builder;

  [[noreturn]] void fail(const std::string& path, const std::string& problem) const {
    throw InputError(file + ": " + (path.empty() ? "" : path + ": ") + problem);
  }

  void check_keys(const json& j, const std::string& path, std::initializer_list<const char*> known) const {
    std::set<std::string> k(known.begin(), known.end());
    for (auto it = j.begin(); it != j.end(); ++it)
      if (!k.count(it.key()))
        builder->warn((path.empty() ? "" : path + ": ") + "unknown key '" + it.key() + "' (ignored)");
  }

  double number(const json& j, const std::string& path) const {
    if (!j.is_number()) fail(path, "expected a number");
    const double x = j.get<double>();
    if (!std::isfinite(x)) fail(path, "number is not finite");
    return x;
  }

  Vec3 vec3(const json& j, const std::string& path) const {
    if (!j.is_array() || j.size() != 3 || !j[0].is_number() || !j[1].is_number() || !j[2].is_number())
      fail(path, "expected 3 numbers");
    // Non-finite values (1e999) are passed on: the builder reports them per polygon.
    return Vec3(j[0].get<double>(), j[1].get<double>(), j[2].get<double>());
  }

  RGB rgb(const json& j, const std::string& path) const {
    if (j.is_number()) return RGB::Constant(j.get<double>());
    if (j.is_array() && j.size() == 3 && j[0].is_number() && j[1].is_number() && j[2].is_number())
      return RGB(j[0].get<double>(), j[1].get<double>(), j[2].get<double>());
    fail(path, "expected a number or 3 numbers [r,g,b]");
  }

  std::vector<Vec3> polygon(const json& j, const std::string& path) const {
    if (!j.is_array()) fail(path, "expected a list of [x,y,z] vertices");
    std::vector<Vec3> v;
    for (size_t i = 0; i < j.size(); ++i) v.push_back(vec3(j[i], path + "[" + std::to_string(i) + "]"));
    return v;
  }

  std::string name(const json& j, const std::string& path, const std::string& fallback) const {
    if (!j.contains("name")) return fallback;
    if (!j["name"].is_string()) fail(path + ".name", "expected a string");
    return j["name"].get<std::string>();
  }

  // transform: {"scale": s | [sx,sy,sz], "rotate_deg": [x,y,z], "translate": [x,y,z]}: scale,
  // then rotations about x, y, z (in that order, degrees, right-handed), then translation.
  Eigen::Affine3d transform(const json& j, const std::string& path) const {
    if (!j.is_object()) fail(path, "expected an object {scale, rotate_deg, translate}");
    check_keys(j, path, {"scale", "rotate_deg", "translate"});
    Vec3 s = Vec3::Ones(), r = Vec3::Zero(), t = Vec3::Zero();
    if (j.contains("scale")) {
      if (j["scale"].is_number())
        s = Vec3::Constant(number(j["scale"], path + ".scale"));
      else
        s = vec3(j["scale"], path + ".scale");
      if (!finite(s) || (s.array() == 0).any()) fail(path + ".scale", "scale must be finite and non-zero");
    }
    if (j.contains("rotate_deg")) r = vec3(j["rotate_deg"], path + ".rotate_deg");
    if (j.contains("translate")) t = vec3(j["translate"], path + ".translate");
    if (!finite(r) || !finite(t)) fail(path, "non-finite transform");
    const double d = M_PI / 180.0;
    Eigen::Affine3d m = Eigen::Translation3d(t) * Eigen::AngleAxisd(r.z() * d, Vec3::UnitZ()) *
                        Eigen::AngleAxisd(r.y() * d, Vec3::UnitY()) * Eigen::AngleAxisd(r.x() * d, Vec3::UnitX()) *
                        Eigen::Scaling(s);
    return m;
  }
};

std::string read_text(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw InputError(path + ": cannot open: no such file");
  if (std::filesystem::is_directory(path, ec)) throw InputError(path + ": cannot read: is a directory");
  std::ifstream in(path, std::ios::binary);
  if (!in) throw InputError(path + ": cannot open: " + std::strerror(errno));
  std::ostringstream ss;
  ss << in.rdbuf();
  if (in.bad()) throw InputError(path + ": cannot read");
  return ss.str();
}

}  // namespace

Scene load_json_scene_impl(const std::string& path);

Scene load_json_scene(const std::string& path) {
  try {
    return load_json_scene_impl(path);
  } catch (const nlohmann::json::exception& e) {
    // Safety net: a type check missed above still becomes a one-line input error.
    throw InputError(path + ": " + std::string(e.what()));
  }
}

Scene load_json_scene_impl(const std::string& path) {
  const std::string text = read_text(path);
  json doc;
  try {
    doc = json::parse(text);
  } catch (const json::parse_error& e) {
    // Line and column of the failing byte.
    size_t line = 1, col = 1;
    const size_t upto = std::min<size_t>(e.byte > 0 ? e.byte - 1 : 0, text.size());
    for (size_t i = 0; i < upto; ++i) {
      if (text[i] == '\n') {
        ++line;
        col = 1;
      } else {
        ++col;
      }
    }
    std::string what = e.what();
    const size_t colon = what.find(": ", what.find("parse error"));
    std::string reason = colon == std::string::npos ? what : what.substr(colon + 2);
    if (reason.rfind("syntax error while parsing value - ", 0) == 0) reason = reason.substr(35);
    throw InputError(path + ": malformed JSON at line " + std::to_string(line) + ", column " + std::to_string(col) +
                     ": " + reason.substr(0, reason.find('\n')));
  } catch (const json::exception& e) {
    // e.g. out_of_range 406 "number overflow parsing '1e999'"
    std::string what = e.what();
    const size_t close = what.find("] ");
    throw InputError(path + ": malformed JSON: " + (close == std::string::npos ? what : what.substr(close + 2)));
  }

  SceneBuilder b(path);
  Reader r{path, &b};
  if (!doc.is_object()) r.fail("", "expected a JSON object with \"objects\" and \"emitters\"");
  r.check_keys(doc, "", {"objects", "emitters", "cameras", "name", "description", "comment"});
  const std::filesystem::path dir = std::filesystem::path(path).parent_path();

  if (!doc.contains("objects")) r.fail("", "missing key \"objects\"");
  if (!doc["objects"].is_array()) r.fail("objects", "expected a list");
  const json& objects = doc["objects"];
  for (size_t i = 0; i < objects.size(); ++i) {
    const json& o = objects[i];
    const std::string at = "objects[" + std::to_string(i) + "]";
    if (!o.is_object()) r.fail(at, "expected an object");
    r.check_keys(o, at, {"name", "polygons", "box", "obj", "transform", "reflectance", "two_sided"});
    const std::string name = r.name(o, at, "object" + std::to_string(i));
    const int kinds = o.contains("polygons") + o.contains("box") + o.contains("obj");
    if (kinds != 1) r.fail(at, "needs exactly one of \"polygons\", \"box\", \"obj\"");
    Eigen::Affine3d xf = Eigen::Affine3d::Identity();
    const bool has_xf = o.contains("transform");
    if (has_xf) xf = r.transform(o["transform"], at + ".transform");
    const bool mirror = xf.linear().determinant() < 0;
    auto apply = [&](std::vector<Vec3> v) {
      for (Vec3& p : v) p = xf * p;
      if (mirror) std::reverse(v.begin(), v.end());
      return v;
    };
    bool has_refl = o.contains("reflectance");
    RGB refl = RGB::Constant(0.5);
    if (has_refl) refl = r.rgb(o["reflectance"], at + ".reflectance");
    bool two_sided = o.contains("obj");
    if (o.contains("two_sided")) {
      if (!o["two_sided"].is_boolean()) r.fail(at + ".two_sided", "expected true or false");
      two_sided = o["two_sided"].get<bool>();
    }
    const std::string where = at + " '" + name + "'";
    if (o.contains("obj")) {
      if (!o["obj"].is_string()) r.fail(at + ".obj", "expected a file name");
      const std::filesystem::path rel = o["obj"].get<std::string>();
      const std::string file = (rel.is_absolute() || dir.empty() ? rel : dir / rel).string();
      ObjData data;
      try {
        data = read_obj(file);
      } catch (const InputError& e) { throw InputError(path + ": " + at + ".obj: " + e.what()); }
      ObjAddOptions opt;
      opt.name_prefix = name + "/";
      opt.reflectance_override = has_refl ? &refl : nullptr;
      opt.two_sided = two_sided;
      if (has_xf) opt.transform = [xf](const Vec3& p) { return Vec3(xf * p); };
      opt.mirror = mirror;
      add_obj(b, data, file, opt);
      continue;
    }
    const ObjectId id = b.add_object(name, refl, two_sided);
    if (o.contains("box")) {
      const json& bx = o["box"];
      if (!bx.is_object() || !bx.contains("min") || !bx.contains("max"))
        r.fail(at + ".box", "expected {\"min\": [x,y,z], \"max\": [x,y,z]}");
      r.check_keys(bx, at + ".box", {"min", "max"});
      const Vec3 lo = r.vec3(bx["min"], at + ".box.min"), hi = r.vec3(bx["max"], at + ".box.max");
      if (!finite(lo) || !finite(hi)) r.fail(at + ".box", "non-finite coordinate");
      if (!(lo.array() < hi.array()).all()) r.fail(at + ".box", "min must be below max on every axis");
      Vec3 c[8];
      for (int k = 0; k < 8; ++k)
        c[k] = xf * Vec3(k & 1 ? hi.x() : lo.x(), k & 2 ? hi.y() : lo.y(), k & 4 ? hi.z() : lo.z());
      if (mirror)  // keep the faces outward: swap the x bit
        for (int k = 0; k < 8; k += 2) std::swap(c[k], c[k + 1]);
      b.add_hexahedron(id, c, where + " box");
      continue;
    }
    const json& polys = o["polygons"];
    if (!polys.is_array()) r.fail(at + ".polygons", "expected a list of polygons");
    if (polys.empty()) r.fail(at + ".polygons", "empty list");
    for (size_t k = 0; k < polys.size(); ++k) {
      const std::string pat = at + ".polygons[" + std::to_string(k) + "]";
      b.add_polygon(id, apply(r.polygon(polys[k], pat)), where + " polygon " + std::to_string(k));
    }
  }

  if (!doc.contains("emitters")) r.fail("", "missing key \"emitters\"");
  if (!doc["emitters"].is_array()) r.fail("emitters", "expected a list");
  const json& emitters = doc["emitters"];
  for (size_t i = 0; i < emitters.size(); ++i) {
    const json& e = emitters[i];
    const std::string at = "emitters[" + std::to_string(i) + "]";
    if (!e.is_object()) r.fail(at, "expected an object");
    r.check_keys(e, at, {"name", "polygon", "holes", "radiance"});
    const std::string name = r.name(e, at, "emitter" + std::to_string(i));
    if (!e.contains("polygon")) r.fail(at, "missing key \"polygon\"");
    if (!e.contains("radiance")) r.fail(at, "missing key \"radiance\"");
    const std::vector<Vec3> v = r.polygon(e["polygon"], at + ".polygon");
    const RGB rad = r.rgb(e["radiance"], at + ".radiance");
    std::vector<std::vector<Vec3>> holes;
    if (e.contains("holes")) {
      if (!e["holes"].is_array()) r.fail(at + ".holes", "expected a list of polygons");
      for (size_t h = 0; h < e["holes"].size(); ++h)
        holes.push_back(r.polygon(e["holes"][h], at + ".holes[" + std::to_string(h) + "]"));
    }
    b.add_emitter(name, v, rad, at + " '" + name + "'", holes);
  }

  if (doc.contains("cameras")) {
    if (!doc["cameras"].is_array()) r.fail("cameras", "expected a list");
    const json& cams = doc["cameras"];
    for (size_t i = 0; i < cams.size(); ++i) {
      const json& c = cams[i];
      const std::string at = "cameras[" + std::to_string(i) + "]";
      if (!c.is_object()) r.fail(at, "expected an object");
      r.check_keys(c, at, {"name", "eye", "target", "up", "fov_deg"});
      Camera cam;
      cam.name = r.name(c, at, i == 0 ? "default" : "camera" + std::to_string(i));
      if (!c.contains("eye")) r.fail(at, "missing key \"eye\"");
      if (!c.contains("target")) r.fail(at, "missing key \"target\"");
      cam.eye = r.vec3(c["eye"], at + ".eye");
      cam.target = r.vec3(c["target"], at + ".target");
      if (c.contains("up")) cam.up = r.vec3(c["up"], at + ".up");
      if (c.contains("fov_deg")) cam.fov_deg = r.number(c["fov_deg"], at + ".fov_deg");
      b.add_camera(cam);
    }
  }
  return b.build();
}

}  // namespace penumbra

// Wavefront OBJ + MTL scenes. The pre-pass below reads every line: it reports
// malformed `v`/`vn`/`f` lines with their number, keeps vertex coordinates in double precision
// (tinyobjloader stores float), and remembers the line of each face. tinyobjloader then parses
// the file (no triangulation, so quads stay quads) and its MTL; faces are matched to their lines
// by order, which tinyobjloader preserves.
#include <tiny_obj_loader.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "io/obj_reader.h"
#include "io/scene_loader.h"

namespace penumbra {
namespace {

[[noreturn]] void fail(const std::string& path, int line, const std::string& problem) {
  throw InputError(path + ": " + (line > 0 ? "line " + std::to_string(line) + ": " : "") + problem);
}

bool parse_double(const std::string& t, double& out) {
  if (t.empty()) return false;
  char* end = nullptr;
  errno = 0;
  out = std::strtod(t.c_str(), &end);
  return end == t.c_str() + t.size();
}

bool parse_int(const std::string& t, long& out) {
  if (t.empty()) return false;
  char* end = nullptr;
  out = std::strtol(t.c_str(), &end, 10);
  return end == t.c_str() + t.size();
}

std::string first_line(const std::string& s) {
  std::string l = s.substr(0, s.find('\n'));
  while (!l.empty() && (l.back() == '\r' || l.back() == ' ')) l.pop_back();
  return l;
}

struct PrePass {
  std::vector<Vec3> vertices;
  std::vector<int> face_lines;
};

// Reads the file text; throws for missing/unreadable files.
std::string read_text(const std::string& path) {
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) fail(path, 0, "cannot open: no such file");
  if (std::filesystem::is_directory(path, ec)) fail(path, 0, "cannot read: is a directory");
  std::ifstream in(path, std::ios::binary);
  if (!in) fail(path, 0, std::string("cannot open: ") + std::strerror(errno));
  std::ostringstream ss;
  ss << in.rdbuf();
  if (in.bad()) fail(path, 0, "cannot read");
  return ss.str();
}

PrePass pre_pass(const std::string& path, const std::string& text) {
  PrePass pp;
  std::istringstream in(text);
  std::string line;
  int lineno = 0, normals = 0, texcoords = 0;
  while (std::getline(in, line)) {
    ++lineno;
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.find('\0') != std::string::npos) fail(path, lineno, "binary data (not an OBJ text file)");
    std::istringstream ls(line);
    std::string key;
    if (!(ls >> key) || key[0] == '#') continue;
    std::vector<std::string> tok;
    for (std::string t; ls >> t;) {
      if (t[0] == '#') break;
      tok.push_back(t);
    }
    if (key == "v" || key == "vn" || key == "vt") {
      const size_t need = key == "vt" ? 1 : 3;
      if (tok.size() < need) fail(path, lineno, "'" + key + "' needs " + std::to_string(need) + " numbers");
      double x[3] = {0, 0, 0};
      for (size_t i = 0; i < tok.size() && i < 3; ++i)
        if (!parse_double(tok[i], x[i])) fail(path, lineno, "'" + key + "': '" + tok[i] + "' is not a number");
      if (key == "v") {
        if (!std::isfinite(x[0]) || !std::isfinite(x[1]) || !std::isfinite(x[2]))
          fail(path, lineno, "vertex coordinate is not finite (NaN or inf)");
        pp.vertices.emplace_back(x[0], x[1], x[2]);
      } else if (key == "vn") {
        ++normals;
      } else {
        ++texcoords;
      }
    } else if (key == "f") {
      if (tok.size() < 3) fail(path, lineno, "face with fewer than 3 vertices (" + std::to_string(tok.size()) + ")");
      for (const std::string& t : tok) {
        // v, v/vt, v//vn, v/vt/vn
        std::string parts[3];
        int k = 0;
        for (char ch : t) {
          if (ch == '/') {
            if (++k > 2) fail(path, lineno, "bad face vertex '" + t + "'");
          } else {
            parts[k] += ch;
          }
        }
        long idx;
        if (!parse_int(parts[0], idx) || idx == 0) fail(path, lineno, "bad face vertex index '" + t + "'");
        const long nv = static_cast<long>(pp.vertices.size());
        if ((idx > 0 && idx > nv) || (idx < 0 && -idx > nv))
          fail(path, lineno,
               "face refers to vertex " + std::to_string(idx) + " but only " + std::to_string(nv) + " are defined");
        long other;
        if (!parts[1].empty() && !parse_int(parts[1], other)) fail(path, lineno, "bad texture index in '" + t + "'");
        if (!parts[2].empty()) {
          if (!parse_int(parts[2], other) || other == 0) fail(path, lineno, "bad normal index in '" + t + "'");
          if ((other > 0 && other > normals) || (other < 0 && -other > normals))
            fail(path, lineno,
                 "face refers to normal " + std::to_string(other) + " but only " + std::to_string(normals) +
                     " are defined");
        }
      }
      pp.face_lines.push_back(lineno);
    }
  }
  (void)texcoords;
  return pp;
}

}  // namespace

ObjData read_obj(const std::string& path) {
  const std::string text = read_text(path);
  PrePass pp = pre_pass(path, text);

  tinyobj::ObjReaderConfig config;
  config.triangulate = false;
  config.vertex_color = false;
  const std::filesystem::path dir = std::filesystem::path(path).parent_path();
  config.mtl_search_path = dir.empty() ? "./" : dir.string() + "/";
  tinyobj::ObjReader reader;
  if (!reader.ParseFromFile(path, config)) fail(path, 0, "malformed OBJ: " + first_line(reader.Error()));

  ObjData data;
  {
    std::istringstream ws(reader.Warning());
    for (std::string w; std::getline(ws, w);)
      if (!first_line(w).empty()) data.warnings.push_back(first_line(w));
  }
  const tinyobj::attrib_t& attrib = reader.GetAttrib();
  const auto& materials = reader.GetMaterials();
  if (attrib.vertices.size() != 3 * pp.vertices.size()) {
    // Should not happen; fall back on tinyobjloader's (float) coordinates.
    data.warnings.push_back("vertex count mismatch with tinyobjloader; using its coordinates");
    pp.vertices.clear();
    for (size_t i = 0; i + 2 < attrib.vertices.size(); i += 3)
      pp.vertices.emplace_back(attrib.vertices[i], attrib.vertices[i + 1], attrib.vertices[i + 2]);
  }
  size_t total_faces = 0;
  for (const auto& sh : reader.GetShapes()) total_faces += sh.mesh.num_face_vertices.size();
  const bool lines_known = total_faces == pp.face_lines.size();
  if (!lines_known) data.warnings.push_back("could not match faces to line numbers");

  bool warned_nomat = false;
  size_t face_counter = 0;
  for (const auto& sh : reader.GetShapes()) {
    std::map<int, size_t> group_of_material;  // material id -> index in data.groups
    const size_t first_group = data.groups.size();
    size_t offset = 0;
    for (size_t f = 0; f < sh.mesh.num_face_vertices.size(); ++f, ++face_counter) {
      const int nfv = sh.mesh.num_face_vertices[f];
      const int mid = f < sh.mesh.material_ids.size() ? sh.mesh.material_ids[f] : -1;
      auto it = group_of_material.find(mid);
      if (it == group_of_material.end()) {
        ObjGroup g;
        g.name = sh.name;
        if (mid >= 0 && mid < static_cast<int>(materials.size())) {
          const auto& m = materials[mid];
          g.material = m.name;
          g.reflectance = RGB(m.diffuse[0], m.diffuse[1], m.diffuse[2]);
          g.radiance = RGB(m.emission[0], m.emission[1], m.emission[2]);
        } else if (!warned_nomat) {
          warned_nomat = true;
          data.warnings.push_back("faces without a material get reflectance 0.5");
        }
        it = group_of_material.emplace(mid, data.groups.size()).first;
        data.groups.push_back(std::move(g));
      }
      ObjFace face;
      face.line = lines_known ? pp.face_lines[face_counter] : 0;
      bool all_normals = true;
      for (int k = 0; k < nfv; ++k) {
        const tinyobj::index_t& ix = sh.mesh.indices[offset + k];
        if (ix.vertex_index < 0 || ix.vertex_index >= static_cast<int>(pp.vertices.size()))
          fail(path, face.line, "face vertex index out of range");
        face.vertices.push_back(pp.vertices[ix.vertex_index]);
        if (ix.normal_index >= 0 && 3 * ix.normal_index + 2 < static_cast<int>(attrib.normals.size()))
          face.normals.emplace_back(attrib.normals[3 * ix.normal_index], attrib.normals[3 * ix.normal_index + 1],
                                    attrib.normals[3 * ix.normal_index + 2]);
        else
          all_normals = false;
      }
      if (!all_normals) face.normals.clear();
      offset += nfv;
      data.groups[it->second].faces.push_back(std::move(face));
    }
    // Names: the group name, with the material when the group uses several, the material
    // when the group has no name.
    const size_t used = data.groups.size() - first_group;
    for (size_t g = first_group; g < data.groups.size(); ++g) {
      ObjGroup& grp = data.groups[g];
      if (grp.name.empty())
        grp.name = grp.material.empty() ? "obj" : grp.material;
      else if (used > 1 && !grp.material.empty())
        grp.name += "/" + grp.material;
    }
  }
  return data;
}

void add_obj(SceneBuilder& builder, const ObjData& data, const std::string& file, const ObjAddOptions& opt) {
  auto at = [&](const std::string& loc) { return file.empty() ? loc : file + ": " + loc; };
  for (const std::string& w : data.warnings) builder.warn(at(w));
  // Emitter faces of one material, oriented (below) and merged where adjacent and coplanar:
  // a disc fanned into triangles is one polygonal light, not many (scene/builder.h).
  struct EmitterFaces {
    const ObjGroup* group;
    std::vector<std::vector<Vec3>> faces;
    std::vector<int> lines;
  };
  std::vector<EmitterFaces> emitter_faces;
  std::map<std::string, int> emitter_count;
  int flipped = 0;
  for (const ObjGroup& g : data.groups) {
    auto xf = [&](std::vector<Vec3> v) {
      if (opt.transform)
        for (Vec3& p : v) p = opt.transform(p);
      if (opt.mirror) std::reverse(v.begin(), v.end());
      return v;
    };
    if (g.emitter()) {
      EmitterFaces ef{&g, {}, {}};
      for (const ObjFace& f : g.faces) {
        std::vector<Vec3> v = f.vertices;
        // Orientation: OBJ winding is often inconsistent; when the file's vertex normals all
        // disagree with the winding, follow the normals.
        if (!f.normals.empty() && v.size() >= 3) {
          Vec3 n = Vec3::Zero();
          for (size_t i = 0; i < v.size(); ++i) n += (v[i] - v[0]).cross(v[(i + 1) % v.size()] - v[0]);
          bool all_opposite = true;
          for (const Vec3& vn : f.normals)
            if (!(vn.dot(n) < 0)) all_opposite = false;
          if (all_opposite) {
            std::reverse(v.begin(), v.end());
            ++flipped;
          }
        }
        ef.faces.push_back(xf(v));
        ef.lines.push_back(f.line);
      }
      emitter_faces.push_back(std::move(ef));
      continue;
    }
    const RGB refl = opt.reflectance_override ? *opt.reflectance_override : g.reflectance;
    const ObjectId o = builder.add_object(opt.name_prefix + g.name, refl, opt.two_sided);
    for (const ObjFace& f : g.faces)
      builder.add_polygon_lenient(o, xf(f.vertices),
                                  at(f.line > 0 ? "line " + std::to_string(f.line) : "object '" + g.name + "'"));
  }
  std::vector<std::vector<MergedFace>> merged;
  for (const EmitterFaces& ef : emitter_faces) {
    Bounds3 box;
    for (const auto& f : ef.faces)
      for (const Vec3& p : f) box.extend(p);
    merged.push_back(merge_coplanar_faces(ef.faces, SceneBuilder::kWeldRelTol * box.extent()));
    emitter_count[ef.group->material] += static_cast<int>(merged.back().size());
  }
  std::map<std::string, int> emitter_index;
  for (size_t i = 0; i < emitter_faces.size(); ++i) {
    const EmitterFaces& ef = emitter_faces[i];
    const ObjGroup& g = *ef.group;
    for (const MergedFace& mf : merged[i]) {
      const int k = emitter_index[g.material]++;
      const std::string name =
          opt.name_prefix + g.material + (emitter_count[g.material] > 1 ? "#" + std::to_string(k) : "");
      const int line = ef.lines[mf.faces[0]];
      builder.add_emitter(name, mf.vertices, g.radiance,
                          at(line > 0 ? "line " + std::to_string(line) : "emitter '" + name + "'"), mf.holes);
    }
  }
  if (flipped > 0)
    builder.warn(at(std::to_string(flipped)) +
                 " emitter face(s) wound against their vertex normals; reversed to follow the normals");
}

Scene load_obj_scene(const std::string& path) {
  ObjData data = read_obj(path);
  SceneBuilder b(path);
  ObjAddOptions opt;
  // The builder prefixes its own source; OBJ messages already name the file, so use a bare
  // location (the builder's source is the same file).
  add_obj(b, data, "", opt);
  return b.build();
}

}  // namespace penumbra

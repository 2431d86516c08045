#include "cli/csv.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <map>
#include <sstream>

#include "io/output_file.h"
#include "scene/error.h"

namespace penumbra {
namespace {

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream ss(line);
  std::string cell;
  while (std::getline(ss, cell, ',')) {
    const size_t a = cell.find_first_not_of(" \t\r"), b = cell.find_last_not_of(" \t\r");
    out.push_back(a == std::string::npos ? "" : cell.substr(a, b - a + 1));
  }
  return out;
}

}  // namespace

std::vector<ShadingPoint> read_points_csv(const std::string& path) {
  std::ifstream f(path);
  if (!f) throw InputError(path + ": cannot open points file");
  std::string line;
  if (!std::getline(f, line)) throw InputError(path + ": empty file (expected header x,y,z,nx,ny,nz)");
  const std::vector<std::string> header = split(line);
  const char* names[6] = {"x", "y", "z", "nx", "ny", "nz"};
  int col[6];
  for (int k = 0; k < 6; ++k) {
    col[k] = -1;
    for (size_t i = 0; i < header.size(); ++i)
      if (header[i] == names[k]) col[k] = int(i);
    if (col[k] < 0)
      throw InputError(path + ": line 1: header lacks column '" + names[k] + "' (expected x,y,z,nx,ny,nz)");
  }
  std::vector<ShadingPoint> pts;
  for (int lineno = 2; std::getline(f, line); ++lineno) {
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    const std::vector<std::string> cells = split(line);
    double v[6];
    for (int k = 0; k < 6; ++k) {
      const std::string where = path + ": line " + std::to_string(lineno) + ": column '" + names[k] + "'";
      if (col[k] >= int(cells.size())) throw InputError(where + " is missing");
      try {
        size_t used = 0;
        v[k] = std::stod(cells[col[k]], &used);
        if (used != cells[col[k]].size()) throw std::invalid_argument("trailing");
      } catch (const std::exception&) { throw InputError(where + ": '" + cells[col[k]] + "' is not a number"); }
      if (!std::isfinite(v[k])) throw InputError(where + ": not finite");
    }
    const Vec3 n(v[3], v[4], v[5]);
    if (!(n.norm() > 0)) throw InputError(path + ": line " + std::to_string(lineno) + ": zero normal");
    pts.push_back({Vec3(v[0], v[1], v[2]), n.normalized(), -1});
  }
  return pts;
}

void write_irradiance_csv(const std::string& path, const std::vector<ShadingPoint>& pts,
                          const std::vector<Estimate>& vals) {
  bool colour = false;
  for (const Estimate& e : vals) colour |= e.value[0] != e.value[1] || e.value[1] != e.value[2];
  // Formatted in memory, then written whole (io/output_file.h).
  std::string text;
  char buf[512];
  auto out = [&](int n) { text.append(buf, size_t(std::max(0, std::min<int>(n, sizeof buf - 1)))); };
  out(std::snprintf(buf, sizeof buf, "x,y,z,nx,ny,nz,irradiance,stderr%s\n",
                    colour ? ",irradiance_r,irradiance_g,irradiance_b,stderr_r,stderr_g,stderr_b" : ""));
  for (size_t i = 0; i < pts.size(); ++i) {
    const ShadingPoint& p = pts[i];
    const Estimate& e = vals[i];
    // A mean of channels has the standard error of the mean of (correlated) channels: bound it
    // by the mean of the channel errors.
    out(std::snprintf(buf, sizeof buf, "%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g", p.p.x(), p.p.y(), p.p.z(),
                      p.n.x(), p.n.y(), p.n.z(), e.value.mean(), e.stderr_.mean()));
    if (colour)
      out(std::snprintf(buf, sizeof buf, ",%.17g,%.17g,%.17g,%.17g,%.17g,%.17g", e.value[0], e.value[1], e.value[2],
                        e.stderr_[0], e.stderr_[1], e.stderr_[2]));
    text += '\n';
  }
  write_output_text(path, text);
}

}  // namespace penumbra

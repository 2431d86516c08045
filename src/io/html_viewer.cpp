#include "io/html_viewer.h"

#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "io/output_file.h"
#include "scene/error.h"

namespace penumbra {
namespace {

std::string base64(const std::string& in) {
  static const char* k = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  out.reserve((in.size() + 2) / 3 * 4);
  size_t i = 0;
  for (; i + 2 < in.size(); i += 3) {
    const unsigned v = (unsigned char)in[i] << 16 | (unsigned char)in[i + 1] << 8 | (unsigned char)in[i + 2];
    out += k[v >> 18], out += k[(v >> 12) & 63], out += k[(v >> 6) & 63], out += k[v & 63];
  }
  if (i + 1 == in.size()) {
    const unsigned v = (unsigned char)in[i] << 16;
    out += k[v >> 18], out += k[(v >> 12) & 63], out += "==";
  } else if (i + 2 == in.size()) {
    const unsigned v = (unsigned char)in[i] << 16 | (unsigned char)in[i + 1] << 8;
    out += k[v >> 18], out += k[(v >> 12) & 63], out += k[(v >> 6) & 63], out += '=';
  }
  return out;
}

std::string html_escape(const std::string& s) {
  std::string o;
  for (char c : s) o += c == '<' ? "&lt;" : c == '>' ? "&gt;" : c == '&' ? "&amp;" : std::string(1, c);
  return o;
}

}  // namespace

std::string viewer_bundle_path() {
  if (const char* env = std::getenv("PENUMBRA_VIEWER"); env && *env) {
    if (!std::filesystem::exists(env)) throw InputError(std::string(env) + ": PENUMBRA_VIEWER names no file");
    return env;
  }
  std::error_code ec;
  const auto exe = std::filesystem::read_symlink("/proc/self/exe", ec);
  const auto p = exe.parent_path() / "viewer" / "penumbra-viewer.js";
  if (ec || !std::filesystem::exists(p))
    throw InputError("--html: the viewer bundle " + p.string() +
                     " is not built (needs node and `npm ci` in viewer/: scripts/setup.sh, then rebuild)");
  return p.string();
}

std::string viewer_html(const std::string& title, const std::string& glb, const std::string& bundle_path) {
  std::ifstream in(bundle_path, std::ios::binary);
  if (!in) throw InputError(bundle_path + ": cannot read the viewer bundle");
  std::stringstream js;
  js << in.rdbuf();
  std::string code = js.str();
  // An inline script ends at the first "</script": escape it (valid in JS strings and regexes).
  for (size_t at = 0; (at = code.find("</script", at)) != std::string::npos; at += 2) code.replace(at, 2, "<\\/");
  std::ostringstream f;
  f << "<!doctype html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\n<title>penumbra: " << html_escape(title)
    << "</title>\n<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">\n"
       "<style>html,body{margin:0;height:100%;overflow:hidden;background:#000}canvas{display:block}</style>\n"
       "</head><body>\n<script id=\"penumbra-glb\" type=\"application/octet-stream\">"
    << base64(glb) << "</script>\n<script>\n"
    << code
    << "\n</script>\n<script>PenumbraViewer.start(document.getElementById('penumbra-glb').textContent);</script>\n</"
       "body></html>\n";
  return f.str();
}

void write_viewer_html(const std::string& path, const std::string& title, const std::string& glb,
                       const std::string& bundle_path) {
  write_output_text(path, viewer_html(title, glb, bundle_path));  // whole or not at all
}

}  // namespace penumbra

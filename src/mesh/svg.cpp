// SVG output of a receiver mesh (see svg.h; paper Fig. 10(a)).
#include "mesh/svg.h"

#include <fstream>
#include <sstream>
#include <stdexcept>

namespace penumbra {

const char* svg_colour(SurfaceType t) {
  switch (t) {
    case SurfaceType::D0Contact:
      return "#7b3294";
    case SurfaceType::EmitterVertexEdge:
      return "#d7191c";
    case SurfaceType::EmitterEdgeVertex:
      return "#2c7bb6";
    case SurfaceType::NonEmitterEV:
      return "#1a9641";
    case SurfaceType::EeEE:
      return "#fdae61";
    case SurfaceType::EEE:
      return "#e7298a";
    case SurfaceType::EmitterPlane:
      return "#999999";
    case SurfaceType::PolygonBoundary:
      return "#000000";
  }
  return "#888888";
}

const char* svg_colour(FaceClass c) {
  switch (c) {
    case FaceClass::Unknown:
      return "none";
    case FaceClass::Light:
      return "#fff6c8";
    case FaceClass::Penumbra:
      return "#b4b4b4";
    case FaceClass::Umbra:
      return "#4a4a4a";
  }
  return "none";
}

std::string mesh_to_svg(const ReceiverMesh& m, const SvgOptions& opt) {
  Box2 box;
  for (const Vec2& p : m.outline()) box.extend(p);
  const double w = std::max(box.hi.x() - box.lo.x(), 1e-300), h = std::max(box.hi.y() - box.lo.y(), 1e-300);
  const double margin = 10, s = (opt.width_px - 2 * margin) / w;
  const double W = opt.width_px, H = h * s + 2 * margin + (opt.legend ? 22 : 0);
  auto X = [&](const Vec2& p) { return margin + (p.x() - box.lo.x()) * s; };
  auto Y = [&](const Vec2& p) { return margin + (box.hi.y() - p.y()) * s; };  // y up
  std::ostringstream o;
  o.precision(7);
  o << "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"" << W << "\" height=\"" << H << "\" viewBox=\"0 0 " << W
    << " " << H << "\">\n<rect width=\"100%\" height=\"100%\" fill=\"white\"/>\n<g id=\"faces\">\n";
  for (int f = 1; f < m.num_faces(); ++f) {
    const FaceClass c = m.face_class(FaceHandle(f));
    if (c == FaceClass::Unknown) continue;
    o << "<path fill-rule=\"evenodd\" fill=\"" << svg_colour(c) << "\" stroke=\"none\" d=\"";
    for (const auto& loop : m.boundary_polylines(FaceHandle(f), opt.samples_per_arc)) {
      for (size_t i = 0; i < loop.size(); ++i) o << (i ? " L" : "M") << X(loop[i]) << " " << Y(loop[i]);
      o << " Z ";
    }
    o << "\"/>\n";
  }
  o << "</g>\n<g id=\"edges\" fill=\"none\" stroke-linecap=\"round\">\n";
  std::vector<Vec2> pts;
  for (int e = 0; e < m.num_edges(); ++e) {
    const GeneratorList& g = m.generators(EdgeHandle(e));
    SurfaceType t = g.empty() ? SurfaceType::PolygonBoundary : g.front().type;
    for (const Generator& x : g)
      if (x.type != SurfaceType::PolygonBoundary) {
        t = x.type;
        break;
      }
    pts.clear();
    m.curve(EdgeHandle(e)).polyline(pts, opt.samples_per_arc);
    o << "<path stroke=\"" << svg_colour(t) << "\" stroke-width=\"" << opt.stroke_px << "\" d=\"";
    for (size_t i = 0; i < pts.size(); ++i) o << (i ? " L" : "M") << X(pts[i]) << " " << Y(pts[i]);
    o << "\"/>\n";
  }
  o << "</g>\n";
  if (opt.legend) {
    o << "<g id=\"legend\" font-family=\"sans-serif\" font-size=\"11\">\n";
    double x = margin;
    const double y = H - 8;
    for (int i = 0; i < kSurfaceTypeCount; ++i) {
      const SurfaceType t = SurfaceType(i);
      o << "<line x1=\"" << x << "\" y1=\"" << y - 4 << "\" x2=\"" << x + 14 << "\" y2=\"" << y - 4 << "\" stroke=\""
        << svg_colour(t) << "\" stroke-width=\"2\"/><text x=\"" << x + 17 << "\" y=\"" << y << "\">" << to_string(t)
        << "</text>\n";
      x += 20 + 7.0 * to_string(t).size();
    }
    o << "</g>\n";
  }
  o << "</svg>\n";
  return o.str();
}

}  // namespace penumbra

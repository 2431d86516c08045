// SVG picture of one receiver mesh, in the spirit of Drettakis & Fiume 1994 Fig. 10(a): faces
// shaded by their class (light / penumbra / umbra, when set), edges coloured by the type of
// their generating discontinuity surface (§3.1's generator lists), arcs drawn as fine polylines.
#pragma once
#include <string>

#include "mesh/receiver_mesh.h"

namespace penumbra {

struct SvgOptions {
  double width_px = 800;  // picture width; height follows the receiver's aspect ratio
  int samples_per_arc = 48;
  double stroke_px = 1.2;
  bool legend = true;
};

// Colour used for an edge whose first (non-boundary) generator has this type.
const char* svg_colour(SurfaceType t);
const char* svg_colour(FaceClass c);

// The SVG document (callers write it with io/output_file.h: whole or not at all).
std::string mesh_to_svg(const ReceiverMesh& m, const SvgOptions& opt = SvgOptions());

}  // namespace penumbra

// SVG output of a receiver mesh (paper Fig. 10(a) style): one path per edge coloured by its
// generator type, filled faces for classified faces, y axis pointing up.
#include <gtest/gtest.h>

#include <unistd.h>

#include <cstdio>
#include <fstream>

#include "io/output_file.h"
#include "mesh/svg.h"

using namespace penumbra;

namespace {
size_t count(const std::string& s, const std::string& what) {
  size_t n = 0;
  for (size_t p = s.find(what); p != std::string::npos; p = s.find(what, p + 1)) ++n;
  return n;
}
}  // namespace

TEST(MeshSvg, EdgesColouredByGeneratorFacesByClass) {
  ReceiverMesh m({Vec2(0, 0), Vec2(2, 0), Vec2(2, 1), Vec2(0, 1)});
  Generator ev;
  ev.type = SurfaceType::EmitterVertexEdge;
  ev.surface = 1;
  m.insert(Curve::segment(Vec2(0.5, -1), Vec2(0.5, 2)), ev);
  Generator eee;
  eee.type = SurfaceType::EEE;
  eee.surface = 2;
  for (const Curve& a : x_monotone_arcs(Conic::ellipse(Vec2(1.3, 0.5), 0.4, 0.3), Vec2(0, 0), Vec2(2, 1)))
    m.insert(a, eee);
  ASSERT_EQ(m.validate(), "");
  m.set_face_class(m.locate(Vec2(0.2, 0.5)).face, FaceClass::Light);
  m.set_face_class(m.locate(Vec2(1.3, 0.5)).face, FaceClass::Umbra);
  SvgOptions no_legend;
  no_legend.legend = false;
  const std::string svg = mesh_to_svg(m, no_legend);
  EXPECT_NE(mesh_to_svg(m).find("EmitterVertexEdge"), std::string::npos);  // legend
  EXPECT_EQ(svg.rfind("<svg", 0), 0u);
  EXPECT_NE(svg.find("</svg>"), std::string::npos);
  EXPECT_EQ(count(svg, "stroke=\"#d7191c\" stroke-width"), 1u);  // the EV segment's one inside piece
  EXPECT_EQ(count(svg, "stroke=\"#e7298a\" stroke-width"), 2u);  // two x-monotone arcs
  EXPECT_EQ(count(svg, "<path fill-rule"), 2u);                  // two classified faces
  EXPECT_NE(svg.find(svg_colour(FaceClass::Umbra)), std::string::npos);
  const std::string path = ::testing::TempDir() + "/mesh_svg_test-" + std::to_string(::getpid()) + ".svg";
  write_output_text(path, svg);
  std::ifstream f(path);
  const std::string back((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  EXPECT_EQ(back, svg);
  std::remove(path.c_str());
}

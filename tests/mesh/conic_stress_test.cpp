// Randomised mixtures of conic arcs (ellipses partly outside the receiver, parabolas,
// hyperbolas) and segments, inserted in random order into one receiver (§3.1, §3.3): the mesh
// must stay valid after every insertion, its face areas must sum to the receiver's area, and
// every face's interior point must locate back to that face.
#include <gtest/gtest.h>

#include <cstdlib>
#include <random>

#include "mesh/receiver_mesh.h"

using namespace penumbra;

TEST(ConicStress, RandomArcsAndSegments) {
  int failures = 0;
  unsigned count = 150;  // MESH_ORACLE_SCALE=k runs k times as many (soak testing)
  if (const char* sc = std::getenv("MESH_ORACLE_SCALE")) count *= unsigned(std::max(1, std::atoi(sc)));
  for (unsigned seed = 0; seed < count && failures < 5; ++seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> U(0, 1);
    std::vector<Curve> curves;
    const Vec2 lo(0, 0), hi(1, 1);
    const int ne = 1 + int(rng() % 4);
    for (int i = 0; i < ne; ++i) {
      const Conic q = Conic::ellipse(Vec2(-0.1 + 1.2 * U(rng), -0.1 + 1.2 * U(rng)), 0.05 + 0.3 * U(rng),
                                     0.05 + 0.3 * U(rng), 3 * U(rng));
      for (const Curve& c : x_monotone_arcs(q, lo - Vec2(0.5, 0.5), hi + Vec2(0.5, 0.5))) curves.push_back(c);
    }
    if (rng() % 2) {  // a parabola or a hyperbola, rotated and shifted
      const Conic base = rng() % 2 ? Conic{1, 0, 0, 0, -4, 0} : Conic{1, 0, -1, 0, 0, -0.02};
      const Conic q = base.transformed(3 * U(rng), Vec2(U(rng), U(rng)));
      for (const Curve& c : x_monotone_arcs(q, lo - Vec2(0.2, 0.2), hi + Vec2(0.2, 0.2))) curves.push_back(c);
    }
    const int ns = 2 + int(rng() % 7);
    for (int i = 0; i < ns; ++i)
      curves.push_back(Curve::segment(Vec2(-0.2 + 1.4 * U(rng), -0.2 + 1.4 * U(rng)),
                                      Vec2(-0.2 + 1.4 * U(rng), -0.2 + 1.4 * U(rng))));
    std::shuffle(curves.begin(), curves.end(), rng);
    ReceiverMesh::Options opt;
    opt.validate_each_insert = true;
    ReceiverMesh m({Vec2(0, 0), Vec2(1, 0), Vec2(1, 1), Vec2(0, 1)}, opt);
    std::string err;
    try {
      for (size_t i = 0; i < curves.size(); ++i) {
        Generator g;
        g.type = curves[i].is_arc() ? SurfaceType::EEE : SurfaceType::EmitterVertexEdge;
        g.surface = int(i);
        m.insert(curves[i], g);
      }
      double total = 0;
      for (int f = 1; f < m.num_faces(); ++f) total += m.area(FaceHandle(f));
      if (std::abs(total - 1.0) > 1e-9) err = "areas sum to " + std::to_string(total);
      for (int f = 1; f < m.num_faces() && err.empty(); ++f) {
        const LocateResult r = m.locate(m.interior_point(FaceHandle(f)));
        if (r.kind != LocateResult::Kind::Face || r.face != FaceHandle(f))
          err = "interior point of face " + std::to_string(f) + " locates elsewhere";
      }
    } catch (const std::exception& e) { err = e.what(); }
    if (!err.empty()) {
      ++failures;
      ADD_FAILURE() << "seed " << seed << " (" << curves.size() << " curves): " << err;
    }
  }
}

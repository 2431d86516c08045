// Receiver-mesh insertion benchmark (Drettakis & Fiume 1994, §3.1 and Table 1's statistic p):
// shadow-like chains — closed polygons of 4..12 edges, scattered over one receiver and
// overlapping — inserted edge by edge, with the last-edge hint (chains continue at the previous
// end vertex; new chains walk from the previous insertion point) or without it (every new
// chain located by ray shooting). The polygons' size shrinks as 1/sqrt(count) so the expected
// coverage (about one shadow per point) and hence the local overlap stay the same at every N:
// the time per insertion should then stay flat.
//
//   build-mesh/bench_mesh --benchmark_repetitions=5 --benchmark_report_aggregates_only=true
#include <benchmark/benchmark.h>

#include <random>

#include "mesh/receiver_mesh.h"

using namespace penumbra;

namespace {

std::vector<std::vector<Vec2>> shadow_polygons(int edges, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> U(0, 1);
  std::vector<std::vector<Vec2>> polys;
  const double npoly = edges / 8.0;
  const double r0 = std::sqrt(1.0 / (M_PI * npoly));
  int total = 0;
  while (total < edges) {
    const int nv = std::min(4 + int(rng() % 9), std::max(3, edges - total));
    const Vec2 c(U(rng), U(rng));
    const double r = r0 * (0.5 + U(rng));
    std::vector<double> ang;
    for (int i = 0; i < nv; ++i) ang.push_back(2 * M_PI * U(rng));
    std::sort(ang.begin(), ang.end());
    std::vector<Vec2> p;
    for (double a : ang) p.push_back(c + r * (0.6 + 0.4 * U(rng)) * Vec2(std::cos(a), std::sin(a)));
    polys.push_back(p);
    total += nv;
  }
  return polys;
}

void BM_InsertShadowChains(benchmark::State& state) {
  const int edges = int(state.range(0));
  const bool use_hint = state.range(1) != 0;
  const auto polys = shadow_polygons(edges, 12345);
  const std::vector<Vec2> receiver{Vec2(0, 0), Vec2(1, 0), Vec2(1, 1), Vec2(0, 1)};
  MeshStats st;
  long faces = 0;
  long inserted = 0;
  for (auto _ : state) {
    ReceiverMesh::Options opt;
    opt.validate_each_insert = false;
    ReceiverMesh m(receiver, opt);
    Generator g;
    g.type = SurfaceType::EmitterVertexEdge;
    InsertHint hint;
    inserted = 0;
    for (const auto& p : polys) {
      for (size_t i = 0; i < p.size(); ++i) {
        g.surface = int(inserted++);
        const InsertResult r = m.insert(Curve::segment(p[i], p[(i + 1) % p.size()]), g, use_hint ? hint : InsertHint());
        hint = r.hint;
      }
    }
    st = m.stats();
    faces = m.num_faces();
    benchmark::DoNotOptimize(faces);
  }
  state.counters["edges_in"] = double(inserted);
  state.counters["p"] = st.average_p();
  state.counters["faces"] = double(faces);
  state.counters["hint_hits"] = double(st.hint_vertex_hits);
  state.counters["walks"] = double(st.walks);
  state.counters["ray_shoots"] = double(st.point_locations);
  state.counters["t_insert"] =
      benchmark::Counter(double(inserted), benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}

}  // namespace

BENCHMARK(BM_InsertShadowChains)
    ->ArgNames({"edges", "hint"})
    ->ArgsProduct({{1000, 10000, 100000}, {1, 0}})
    ->Unit(benchmark::kMillisecond);

BENCHMARK_MAIN();

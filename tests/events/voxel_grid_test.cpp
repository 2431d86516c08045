// The voxel grid (§3.2.1) is a filter: its candidates for a query must include every polygon
// that really meets the query. Checked against brute force over all polygons, where "meets" is
// computed by clipping each polygon with half-spaces (geometry/clip_polygon_to_halfspace), an
// independent route from the grid's cell scan.
#include <gtest/gtest.h>

#include <algorithm>
#include <random>
#include <set>

#include "events/voxel_grid.h"
#include "geometry/polygon.h"
#include "scene/builtin.h"

namespace penumbra {
namespace {

std::vector<Vec3> polygon_points(const Scene& s, const Polygon& p) {
  std::vector<Vec3> out;
  for (int i = 0; i < int(p.vertices.size()); ++i) out.push_back(s.vertex(p, i));
  return out;
}

// Does the polygon meet the intersection of the half-spaces n.x >= offset?
bool meets(std::vector<Vec3> poly, const std::vector<std::pair<Vec3, double>>& halfspaces) {
  for (const auto& [n, off] : halfspaces) {
    poly = clip_polygon_to_halfspace(poly, n, off);
    if (poly.empty()) return false;
  }
  return true;
}

// A convex query polygon as half-spaces: a slab of thickness 2 eps around its plane and one
// half-space per edge (inward).
std::vector<std::pair<Vec3, double>> convex_query(const std::vector<Vec3>& q, const Vec3& n, double eps) {
  std::vector<std::pair<Vec3, double>> h{{n, n.dot(q[0]) - eps}, {-n, -n.dot(q[0]) - eps}};
  for (size_t i = 0; i < q.size(); ++i) {
    const Vec3 a = q[i], b = q[(i + 1) % q.size()];
    const Vec3 in = n.cross(b - a).normalized();  // CCW about n: the inside is to the left
    h.push_back({in, in.dot(a) - eps});
  }
  return h;
}

// Uniform random points in a box, from a seeded stream.
struct RandomPoints {
  Bounds3 box;
  std::mt19937_64 rng;
  std::uniform_real_distribution<double> u{0, 1};
  RandomPoints(const Bounds3& b, uint64_t seed) : box(b), rng(seed) {}
  Vec3 operator()() {
    const double x = u(rng), y = u(rng), z = u(rng);
    return box.lo + Vec3(x, y, z).cwiseProduct(box.diagonal());
  }
};

class VoxelGridOracle : public ::testing::TestWithParam<const char*> {};

TEST_P(VoxelGridOracle, CandidatesContainEveryPolygonMet) {
  const Scene scene = make_builtin_scene(GetParam());
  const VoxelGrid grid(scene);
  const Bounds3 box = scene.bounds();
  const double eps = 1e-9 * box.extent();
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> u(0, 1);
  auto random_in_box = [&] {
    return Vec3(box.lo.x() + u(rng) * box.diagonal().x(), box.lo.y() + u(rng) * box.diagonal().y(),
                box.lo.z() + u(rng) * box.diagonal().z());
  };
  std::vector<uint32_t> stamp(grid.polygon_count(), 0);
  uint32_t query = 0;
  long met_total = 0, candidates_total = 0;
  for (int trial = 0; trial < 300; ++trial) {
    // A random triangle or a random quad (a triangle's parallelogram), both convex.
    const Vec3 a = random_in_box(), b = random_in_box(), c = random_in_box();
    std::vector<Vec3> q{a, b, c};
    if (trial % 2) q.push_back(a + c - b);
    const Vec3 n = (b - a).cross(c - a).normalized();
    std::vector<PolygonId> got;
    grid.polygons_near_convex_polygon(q, n, stamp, query, got);
    const std::set<PolygonId> have(got.begin(), got.end());
    EXPECT_EQ(have.size(), got.size()) << "a candidate reported twice";
    const auto h = convex_query(q, n, eps);
    for (PolygonId p = 0; p < PolygonId(scene.polygons.size()); ++p) {
      if (!meets(polygon_points(scene, scene.polygons[p]), h)) continue;
      ++met_total;
      EXPECT_TRUE(have.count(p)) << GetParam() << " trial " << trial << ": polygon " << p << " meets the query";
    }
    candidates_total += long(got.size());
  }
  // The filter must also filter: fewer candidates than all polygons for every query.
  EXPECT_GT(met_total, 0);
  EXPECT_LT(candidates_total, 300L * long(scene.polygons.size()));
}

TEST_P(VoxelGridOracle, BoxCandidatesContainEveryPolygonMet) {
  const Scene scene = make_builtin_scene(GetParam());
  const VoxelGrid grid(scene);
  const Bounds3 box = scene.bounds();
  std::mt19937_64 rng(9);
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<uint32_t> stamp(grid.polygon_count(), 0);
  uint32_t query = 0;
  for (int trial = 0; trial < 200; ++trial) {
    Bounds3 q;
    for (int k = 0; k < 2; ++k)
      q.extend(Vec3(box.lo.x() + u(rng) * box.diagonal().x(), box.lo.y() + u(rng) * box.diagonal().y(),
                    box.lo.z() + u(rng) * box.diagonal().z()));
    std::vector<PolygonId> got;
    grid.polygons_in_box(q, stamp, query, got);
    const std::set<PolygonId> have(got.begin(), got.end());
    const std::vector<std::pair<Vec3, double>> h{{Vec3::UnitX(), q.lo.x()}, {-Vec3::UnitX(), -q.hi.x()},
                                                 {Vec3::UnitY(), q.lo.y()}, {-Vec3::UnitY(), -q.hi.y()},
                                                 {Vec3::UnitZ(), q.lo.z()}, {-Vec3::UnitZ(), -q.hi.z()}};
    for (PolygonId p = 0; p < PolygonId(scene.polygons.size()); ++p)
      if (meets(polygon_points(scene, scene.polygons[p]), h)) {
        EXPECT_TRUE(have.count(p)) << GetParam() << " trial " << trial << ": polygon " << p << " is in the box";
      }
  }
}

// A box cut by a thin slab of random orientation and two half-spaces across it (the shape of
// an EEE casting chunk, events/eee_cast.cpp): every polygon meeting the region is a candidate,
// each once; without half-spaces the region query is the box query.
TEST_P(VoxelGridOracle, RegionCandidatesContainEveryPolygonMet) {
  const Scene scene = make_builtin_scene(GetParam());
  const VoxelGrid grid(scene);
  const Bounds3 box = scene.bounds();
  const double size = box.extent(), tol = 1e-9 * size;
  std::mt19937_64 rng(13);
  std::uniform_real_distribution<double> u(0, 1);
  auto random_in_box = [&] {
    return Vec3(box.lo.x() + u(rng) * box.diagonal().x(), box.lo.y() + u(rng) * box.diagonal().y(),
                box.lo.z() + u(rng) * box.diagonal().z());
  };
  auto random_unit = [&] {
    Vec3 v;
    do v = Vec3(2 * u(rng) - 1, 2 * u(rng) - 1, 2 * u(rng) - 1);
    while (!(v.norm() > 0.1 && v.norm() < 1));
    return Vec3(v.normalized());
  };
  std::vector<uint32_t> stamp(grid.polygon_count(), 0);
  uint32_t query = 0;
  long met_total = 0, region_total = 0, box_total = 0;
  for (int trial = 0; trial < 300; ++trial) {
    Bounds3 q;
    for (int k = 0; k < 2; ++k) q.extend(random_in_box());
    const Vec3 c = random_in_box(), n = random_unit();
    const double half = (trial % 3 == 0 ? 0.001 : 0.05) * size;
    std::vector<VoxelGrid::HalfSpace> planes{{n, n.dot(c) + half}, {-n, -n.dot(c) + half}};
    if (trial % 2) {  // two more across the slab, facing opposite ways
      const Vec3 w = n.cross(random_unit()).normalized();
      planes.push_back({w, w.dot(c) + 0.2 * size});
      planes.push_back({-w, -w.dot(c) + 0.1 * size});
    }
    std::vector<PolygonId> got, in_box;
    grid.polygons_in_region(q, planes, tol, stamp, query, got);
    const std::set<PolygonId> have(got.begin(), got.end());
    EXPECT_EQ(have.size(), got.size()) << "a candidate reported twice";
    grid.polygons_in_box(q, stamp, query, in_box);
    std::vector<std::pair<Vec3, double>> h{{Vec3::UnitX(), q.lo.x()}, {-Vec3::UnitX(), -q.hi.x()},
                                           {Vec3::UnitY(), q.lo.y()}, {-Vec3::UnitY(), -q.hi.y()},
                                           {Vec3::UnitZ(), q.lo.z()}, {-Vec3::UnitZ(), -q.hi.z()}};
    for (const VoxelGrid::HalfSpace& p : planes) h.push_back({-p.n, -p.d});  // n.x <= d as (-n).x >= -d
    for (PolygonId p = 0; p < PolygonId(scene.polygons.size()); ++p) {
      if (!meets(polygon_points(scene, scene.polygons[p]), h)) continue;
      ++met_total;
      EXPECT_TRUE(have.count(p)) << GetParam() << " trial " << trial << ": polygon " << p << " meets the region";
    }
    for (PolygonId p : got)
      EXPECT_TRUE(std::binary_search(in_box.begin(), in_box.end(), p)) << "a candidate outside the box's voxels";
    region_total += long(got.size()), box_total += long(in_box.size());
    std::vector<PolygonId> no_planes;
    grid.polygons_in_region(q, {}, tol, stamp, query, no_planes);
    std::sort(no_planes.begin(), no_planes.end());
    EXPECT_EQ(no_planes, in_box);
  }
  EXPECT_GT(met_total, 0);
  EXPECT_LT(region_total, box_total);  // the half-spaces prune voxels
}

// Region queries that share one query value (the chunks of one EEE cast) with voxel stamps read
// each voxel once: together they list the union of what the queries list on their own, each
// polygon once.
TEST_P(VoxelGridOracle, RegionQueriesSharingAStampListTheirUnion) {
  const Scene scene = make_builtin_scene(GetParam());
  const VoxelGrid grid(scene);
  const Bounds3 box = scene.bounds();
  const double size = box.extent(), tol = 1e-9 * size;
  RandomPoints random_in_box(box, 29);
  std::vector<uint32_t> stamp(grid.polygon_count(), 0), shared(grid.polygon_count(), 0), cells;
  uint32_t query = 0, shared_query = 0;
  long listed = 0;
  for (int trial = 0; trial < 100; ++trial) {
    std::set<PolygonId> alone;
    std::vector<PolygonId> together, got;
    for (int r = 0; r < 4; ++r) {
      Bounds3 q;
      for (int k = 0; k < 2; ++k) q.extend(random_in_box());
      const Vec3 c = random_in_box(), n = (random_in_box() - box.center()).normalized();
      const double half = 0.05 * size;
      const std::vector<VoxelGrid::HalfSpace> planes{{n, n.dot(c) + half}, {-n, -n.dot(c) + half}};
      grid.polygons_in_region(q, planes, tol, stamp, query, got);
      alone.insert(got.begin(), got.end());
      if (r > 0) --shared_query;
      grid.polygons_in_region(q, planes, tol, shared, shared_query, got, &cells);
      together.insert(together.end(), got.begin(), got.end());
    }
    EXPECT_EQ(std::set<PolygonId>(together.begin(), together.end()).size(), together.size()) << "listed twice";
    EXPECT_EQ(std::set<PolygonId>(together.begin(), together.end()), alone) << GetParam() << " trial " << trial;
    listed += long(together.size());
  }
  EXPECT_GT(listed, 0);
}

// The edges of the polygons in a box, sorted and each once, small boxes and large (the two ways
// edges_of_polygons_in_box collects them), against the polygons' own edge lists.
TEST_P(VoxelGridOracle, EdgesOfPolygonsInBoxAreTheirPolygonsEdges) {
  const Scene scene = make_builtin_scene(GetParam());
  const VoxelGrid grid(scene);
  const Bounds3 box = scene.bounds();
  RandomPoints random_in_box(box, 31);
  std::vector<uint32_t> stamp;
  uint32_t query = 0;
  for (int trial = 0; trial < 200; ++trial) {
    const Vec3 c = random_in_box();
    const Vec3 half = (random_in_box() - box.lo) * (trial % 2 ? 0.05 : 0.6);
    const Bounds3 q{c - half, c + half};
    std::vector<PolygonId> polygons, listed;
    std::vector<EdgeId> edges;
    edges_of_polygons_in_box(scene, &grid, q, stamp, query, polygons, edges);
    std::vector<uint32_t> own(grid.polygon_count(), 0);
    uint32_t own_query = 0;
    grid.polygons_in_box(q, own, own_query, listed);
    EXPECT_EQ(polygons, listed);
    std::vector<EdgeId> expected;
    for (PolygonId p : listed)
      for (EdgeId e : scene.polygons[p].edges) expected.push_back(e);
    std::sort(expected.begin(), expected.end());
    expected.erase(std::unique(expected.begin(), expected.end()), expected.end());
    EXPECT_EQ(edges, expected) << GetParam() << " trial " << trial;
  }
}

INSTANTIATE_TEST_SUITE_P(Builtins, VoxelGridOracle, ::testing::Values("simple", "table", "desk", "cornell"));

}  // namespace
}  // namespace penumbra

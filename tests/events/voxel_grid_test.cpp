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

INSTANTIATE_TEST_SUITE_P(Builtins, VoxelGridOracle, ::testing::Values("simple", "table", "desk", "cornell"));

}  // namespace
}  // namespace penumbra

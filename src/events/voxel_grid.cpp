#include "events/voxel_grid.h"

#include <algorithm>
#include <array>
#include <cmath>

namespace penumbra {
namespace {

// Does the plane n.x = d meet the box [lo, hi]? (Projected half-extent against centre distance.)
bool plane_meets_box(const Vec3& n, double d, const Vec3& lo, const Vec3& hi) {
  const Vec3 c = 0.5 * (lo + hi), h = 0.5 * (hi - lo);
  const double r = h.x() * std::abs(n.x()) + h.y() * std::abs(n.y()) + h.z() * std::abs(n.z());
  return std::abs(n.dot(c) - d) <= r * (1 + 1e-9) + 1e-12;
}

}  // namespace

VoxelGrid::VoxelGrid(const Scene& scene) : n_polygons_(scene.polygons.size()) {
  for (const Polygon& p : scene.polygons)
    for (VertexId v : p.vertices) bounds_.extend(scene.vertices[v]);
  if (bounds_.empty()) bounds_.extend(Vec3::Zero());
  // Pad so that geometry on the bounds is strictly inside, and no axis is flat.
  const double pad = 1e-6 * (bounds_.extent() > 0 ? bounds_.extent() : 1.0);  // relative: scale-free grid
  bounds_.lo -= Vec3::Constant(pad);
  bounds_.hi += Vec3::Constant(pad);
  const Vec3 ext = bounds_.diagonal();
  const double target = std::max(1.0, kCellsPerPolygon * double(n_polygons_));
  const double cell = std::cbrt(ext.prod() / target);
  for (int a = 0; a < 3; ++a)
    res_[a] = std::clamp(int(std::ceil(ext[a] / std::max(cell, 1e-300))), 1, kMaxCellsPerAxis);
  cell_size_ = ext.cwiseQuotient(res_.cast<double>());

  // Two passes (count, fill) into a compressed cell -> polygon list.
  std::vector<std::vector<int>> per_cell(cell_count());
  for (PolygonId id = 0; id < PolygonId(scene.polygons.size()); ++id) {
    const Polygon& p = scene.polygons[id];
    Bounds3 b;
    for (VertexId v : p.vertices) b.extend(scene.vertices[v]);
    Eigen::Vector3i lo, hi;
    for (int a = 0; a < 3; ++a) {
      lo[a] = std::clamp(int(std::floor((b.lo[a] - bounds_.lo[a]) / cell_size_[a])), 0, res_[a] - 1);
      hi[a] = std::clamp(int(std::floor((b.hi[a] - bounds_.lo[a]) / cell_size_[a])), 0, res_[a] - 1);
    }
    for (int k = lo.z(); k <= hi.z(); ++k)
      for (int j = lo.y(); j <= hi.y(); ++j)
        for (int i = lo.x(); i <= hi.x(); ++i) {
          const Vec3 clo = bounds_.lo + Vec3(i, j, k).cwiseProduct(cell_size_), chi = clo + cell_size_;
          if (plane_meets_box(p.normal, p.offset, clo, chi)) per_cell[cell_index(i, j, k)].push_back(id);
        }
  }
  cell_start_.assign(cell_count() + 1, 0);
  for (size_t c = 0; c < per_cell.size(); ++c) cell_start_[c + 1] = cell_start_[c] + uint32_t(per_cell[c].size());
  ids_.reserve(cell_start_.back());
  for (const auto& l : per_cell) ids_.insert(ids_.end(), l.begin(), l.end());
}

namespace {

// Sutherland–Hodgman against lo <= x[axis] <= hi, into `out` (convex in, convex out).
void clip_slab(const std::vector<Vec3>& in, int axis, double lo, double hi, std::vector<Vec3>& tmp,
               std::vector<Vec3>& out) {
  auto clip = [axis](const std::vector<Vec3>& src, double bound, double sign, std::vector<Vec3>& dst) {
    dst.clear();
    const size_t n = src.size();
    for (size_t i = 0; i < n; ++i) {
      const Vec3 &a = src[i], &b = src[(i + 1) % n];
      const double da = sign * (a[axis] - bound), db = sign * (b[axis] - bound);
      if (da >= 0) dst.push_back(a);
      if ((da >= 0) != (db >= 0)) dst.push_back(a + (b - a) * (da / (da - db)));
    }
  };
  clip(in, lo, 1.0, tmp);
  clip(tmp, hi, -1.0, out);
}

}  // namespace

void VoxelGrid::polygons_near_convex_polygon(const std::vector<Vec3>& poly, const Vec3& n, std::vector<uint32_t>& stamp,
                                             uint32_t& query, std::vector<PolygonId>& out) const {
  out.clear();
  if (poly.size() < 3) return;
  if (++query == 0) {  // wrapped: reset the stamps once every 2^32 queries
    std::fill(stamp.begin(), stamp.end(), 0u);
    query = 1;
  }
  // Scan conversion: cut the polygon into slabs of cells along the two axes other than its
  // normal's dominant one; the piece in each column of cells spans a short range along the
  // dominant axis. Cost ~ (polygon area / cell area), independent of the grid size. Slabs are
  // padded by a hair so that a polygon on a cell face reaches both cells.
  int dom = 0;
  for (int a = 1; a < 3; ++a)
    if (std::abs(n[a]) > std::abs(n[dom])) dom = a;
  const int a1 = (dom + 1) % 3, a2 = (dom + 2) % 3;
  auto cell_of = [&](int a, double x) {
    return std::clamp(int(std::floor((x - bounds_.lo[a]) / cell_size_[a])), 0, res_[a] - 1);
  };
  Bounds3 pb;
  for (const Vec3& p : poly) pb.extend(p);
  for (int a = 0; a < 3; ++a)
    if (pb.hi[a] < bounds_.lo[a] || pb.lo[a] > bounds_.hi[a]) return;
  const Vec3 pad = 1e-9 * cell_size_;
  std::vector<Vec3> row, cell, tmp;  // small: a convex polygon clipped by slabs
  const int i0 = cell_of(a1, pb.lo[a1]), i1 = cell_of(a1, pb.hi[a1]);
  for (int i = i0; i <= i1; ++i) {
    const double x0 = bounds_.lo[a1] + i * cell_size_[a1];
    clip_slab(poly, a1, x0 - pad[a1], x0 + cell_size_[a1] + pad[a1], tmp, row);
    if (row.size() < 3) continue;
    double ylo = INFINITY, yhi = -INFINITY;
    for (const Vec3& p : row) ylo = std::min(ylo, p[a2]), yhi = std::max(yhi, p[a2]);
    for (int j = cell_of(a2, ylo), j1 = cell_of(a2, yhi); j <= j1; ++j) {
      const double y0 = bounds_.lo[a2] + j * cell_size_[a2];
      clip_slab(row, a2, y0 - pad[a2], y0 + cell_size_[a2] + pad[a2], tmp, cell);
      if (cell.size() < 3) continue;
      double zlo = INFINITY, zhi = -INFINITY;
      for (const Vec3& p : cell) zlo = std::min(zlo, p[dom]), zhi = std::max(zhi, p[dom]);
      if (zhi < bounds_.lo[dom] || zlo > bounds_.hi[dom]) continue;
      for (int k = cell_of(dom, zlo - pad[dom]), k1 = cell_of(dom, zhi + pad[dom]); k <= k1; ++k) {
        Eigen::Vector3i ijk;
        ijk[a1] = i, ijk[a2] = j, ijk[dom] = k;
        append_cell(cell_index(ijk.x(), ijk.y(), ijk.z()), stamp, query, out);
      }
    }
  }
  std::sort(out.begin(), out.end());  // deterministic order for the visibility step
}

bool VoxelGrid::start_box_query(const Bounds3& box, std::vector<uint32_t>& stamp, uint32_t& query,
                                std::vector<PolygonId>& out, Eigen::Vector3i& lo, Eigen::Vector3i& hi) const {
  out.clear();
  if (++query == 0) {
    std::fill(stamp.begin(), stamp.end(), 0u);
    query = 1;
  }
  for (int a = 0; a < 3; ++a) {
    if (box.hi[a] < bounds_.lo[a] || box.lo[a] > bounds_.hi[a]) return false;
    lo[a] = std::clamp(int(std::floor((box.lo[a] - bounds_.lo[a]) / cell_size_[a])), 0, res_[a] - 1);
    hi[a] = std::clamp(int(std::floor((box.hi[a] - bounds_.lo[a]) / cell_size_[a])), 0, res_[a] - 1);
  }
  return true;
}

void VoxelGrid::append_cell(int c, std::vector<uint32_t>& stamp, uint32_t query, std::vector<PolygonId>& out) const {
  for (uint32_t s = cell_start_[c]; s < cell_start_[c + 1]; ++s) {
    const PolygonId id = ids_[s];
    if (stamp[id] == query) continue;
    stamp[id] = query;
    out.push_back(id);
  }
}

void VoxelGrid::polygons_in_box(const Bounds3& box, std::vector<uint32_t>& stamp, uint32_t& query,
                                std::vector<PolygonId>& out) const {
  Eigen::Vector3i lo, hi;
  if (!start_box_query(box, stamp, query, out, lo, hi)) return;
  for (int k = lo.z(); k <= hi.z(); ++k)
    for (int j = lo.y(); j <= hi.y(); ++j)
      for (int i = lo.x(); i <= hi.x(); ++i) { append_cell(cell_index(i, j, k), stamp, query, out); }
  std::sort(out.begin(), out.end());
}

void VoxelGrid::polygons_in_region(const Bounds3& box, const std::vector<HalfSpace>& planes, double tol,
                                   std::vector<uint32_t>& stamp, uint32_t& query, std::vector<PolygonId>& out) const {
  Eigen::Vector3i lo, hi;
  if (!start_box_query(box, stamp, query, out, lo, hi)) return;
  int dom = 2;
  if (!planes.empty()) {
    const Vec3& n = planes.front().n;
    dom = 0;
    for (int a = 1; a < 3; ++a)
      if (std::abs(n[a]) > std::abs(n[dom])) dom = a;
  }
  const int a1 = (dom + 1) % 3, a2 = (dom + 2) % 3;
  // Narrows [i0, i1] along `axis` to the voxels whose slice x[p] in [p0, p1], x[q] in [q0, q1]
  // is not wholly outside a half-space: the lowest point of voxel i under n is m + n_axis x
  // with x its lower face (n_axis > 0) or upper face (n_axis < 0), so i <= c (or i >= c - 1)
  // for c = ((d + tol - m) / n_axis - lo) / size = base - m * scale, per half-space and axis.
  struct Bound {
    double base, scale;
  };
  std::array<Bound, 24> few;
  std::vector<Bound> many(planes.size() > 8 ? planes.size() * 3 : 0);
  Bound* bound = planes.size() > 8 ? many.data() : few.data();
  for (size_t h = 0; h < planes.size(); ++h)
    for (int a = 0; a < 3; ++a) {
      const double nz = planes[h].n[a], inv = 1.0 / (nz * cell_size_[a]);
      bound[3 * h + size_t(a)] = {nz == 0 ? 0.0 : (planes[h].d + tol) * inv - bounds_.lo[a] / cell_size_[a],
                                  nz == 0 ? 0.0 : inv};
    }
  auto narrow = [&](int axis, int p, double p0, double p1, int q, double q0, double q1, int& i0, int& i1) {
    for (size_t h = 0; h < planes.size(); ++h) {
      const Vec3& n = planes[h].n;
      const double m = n[p] * (n[p] > 0 ? p0 : p1) + n[q] * (n[q] > 0 ? q0 : q1);
      const double nz = n[axis];
      if (nz == 0) {
        if (planes[h].d + tol - m < 0) i1 = i0 - 1;
      } else {
        const Bound& bd = bound[3 * h + size_t(axis)];
        const double c = bd.base - m * bd.scale;
        if (std::isnan(c)) continue;
        if (nz > 0 && c < double(i1))
          i1 = c < double(i0) ? i0 - 1 : int(std::floor(c));
        else if (nz < 0 && c - 1 > double(i0))
          i0 = c - 1 > double(i1) ? i1 + 1 : int(std::ceil(c - 1));
      }
      if (i0 > i1) return;
    }
  };
  const double z0 = bounds_.lo[dom] + lo[dom] * cell_size_[dom], z1 = bounds_.lo[dom] + (hi[dom] + 1) * cell_size_[dom];
  const double y0 = bounds_.lo[a2] + lo[a2] * cell_size_[a2], y1 = bounds_.lo[a2] + (hi[a2] + 1) * cell_size_[a2];
  int i0 = lo[a1], i1 = hi[a1];
  narrow(a1, a2, y0, y1, dom, z0, z1, i0, i1);
  for (int i = i0; i <= i1; ++i) {
    const double x0 = bounds_.lo[a1] + i * cell_size_[a1], x1 = x0 + cell_size_[a1];
    int j0 = lo[a2], j1 = hi[a2];
    narrow(a2, a1, x0, x1, dom, z0, z1, j0, j1);
    for (int j = j0; j <= j1; ++j) {
      const double w0 = bounds_.lo[a2] + j * cell_size_[a2], w1 = w0 + cell_size_[a2];
      int k0 = lo[dom], k1 = hi[dom];
      narrow(dom, a1, x0, x1, a2, w0, w1, k0, k1);
      for (int k = k0; k <= k1; ++k) {
        Eigen::Vector3i ijk;
        ijk[a1] = i, ijk[a2] = j, ijk[dom] = k;
        append_cell(cell_index(ijk.x(), ijk.y(), ijk.z()), stamp, query, out);
      }
    }
  }
}

void edges_of_polygons_in_box(const Scene& scene, const VoxelGrid* grid, const Bounds3& box,
                              std::vector<uint32_t>& stamp, uint32_t& query, std::vector<PolygonId>& polygons,
                              std::vector<EdgeId>& edges) {
  polygons.clear();
  if (grid) {
    if (stamp.size() != grid->polygon_count()) stamp.assign(grid->polygon_count(), 0), query = 0;
    grid->polygons_in_box(box, stamp, query, polygons);
  } else {
    for (PolygonId q = 0; q < PolygonId(scene.polygons.size()); ++q) polygons.push_back(q);
  }
  edges.clear();
  for (PolygonId q : polygons)
    for (EdgeId e : scene.polygons[q].edges) edges.push_back(e);
  std::sort(edges.begin(), edges.end());
  edges.erase(std::unique(edges.begin(), edges.end()), edges.end());
}

}  // namespace penumbra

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
    polygon_lo_.push_back(lo), polygon_hi_.push_back(hi);
    polygon_start_.push_back(uint32_t(cells_.size()));
    for (int k = lo.z(); k <= hi.z(); ++k)
      for (int j = lo.y(); j <= hi.y(); ++j)
        for (int i = lo.x(); i <= hi.x(); ++i) {
          const Vec3 clo = bounds_.lo + Vec3(i, j, k).cwiseProduct(cell_size_), chi = clo + cell_size_;
          if (plane_meets_box(p.normal, p.offset, clo, chi)) {
            per_cell[cell_index(i, j, k)].push_back(id);
            cells_.push_back(cell_index(i, j, k));
          }
        }
  }
  polygon_start_.push_back(uint32_t(cells_.size()));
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
                                std::vector<PolygonId>& out, Eigen::Vector3i& lo, Eigen::Vector3i& hi,
                                std::vector<uint32_t>* cell_stamp) const {
  out.clear();
  if (++query == 0) {
    std::fill(stamp.begin(), stamp.end(), 0u);
    if (cell_stamp) std::fill(cell_stamp->begin(), cell_stamp->end(), 0u);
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
  // A box over many voxels (a large part of the grid) reads the same polygons in voxel after
  // voxel: then each polygon is looked at once instead, in order — listed if its own voxels
  // (those it was listed in) meet the box's; the same answer either way.
  const double voxels = double(hi.x() - lo.x() + 1) * (hi.y() - lo.y() + 1) * (hi.z() - lo.z() + 1);
  if (voxels * (1.0 + double(ids_.size()) / double(cell_count())) > 4.0 * double(n_polygons_)) {
    for (PolygonId id = 0; id < PolygonId(n_polygons_); ++id) {
      const Eigen::Vector3i &plo = polygon_lo_[size_t(id)], &phi = polygon_hi_[size_t(id)];
      if ((phi.array() < lo.array()).any() || (plo.array() > hi.array()).any() || stamp[size_t(id)] == query) continue;
      bool met = false;
      if ((plo.array() >= lo.array()).all() && (phi.array() <= hi.array()).all()) {
        met = polygon_start_[size_t(id) + 1] > polygon_start_[size_t(id)];
      } else {
        for (uint32_t s = polygon_start_[size_t(id)]; s < polygon_start_[size_t(id) + 1] && !met; ++s) {
          const int c = cells_[s], i = c % res_.x(), j = (c / res_.x()) % res_.y(), k = c / (res_.x() * res_.y());
          met = i >= lo.x() && i <= hi.x() && j >= lo.y() && j <= hi.y() && k >= lo.z() && k <= hi.z();
        }
      }
      if (!met) continue;
      stamp[size_t(id)] = query;
      out.push_back(id);
    }
    return;
  }
  for (int k = lo.z(); k <= hi.z(); ++k)
    for (int j = lo.y(); j <= hi.y(); ++j)
      for (int i = lo.x(); i <= hi.x(); ++i) { append_cell(cell_index(i, j, k), stamp, query, out); }
  std::sort(out.begin(), out.end());
}

void VoxelGrid::polygons_in_region(const Bounds3& box, const std::vector<HalfSpace>& planes, double tol,
                                   std::vector<uint32_t>& stamp, uint32_t& query, std::vector<PolygonId>& out,
                                   std::vector<uint32_t>* cell_stamp) const {
  Eigen::Vector3i lo, hi;
  if (cell_stamp && cell_stamp->size() != cell_count()) cell_stamp->assign(cell_count(), 0);
  if (!start_box_query(box, stamp, query, out, lo, hi, cell_stamp)) return;
  int dom = 2;
  if (!planes.empty()) {
    const Vec3& n = planes.front().n;
    dom = 0;
    for (int a = 1; a < 3; ++a)
      if (std::abs(n[a]) > std::abs(n[dom])) dom = a;
  }
  const int a1 = (dom + 1) % 3, a2 = (dom + 2) % 3;
  // A half-space cuts a column of voxels along `axis` to an interval: the lowest point of voxel
  // i under n is m + n_axis x with x its lower face (n_axis > 0) or upper face (n_axis < 0), m
  // the lowest the column's cross-section reaches, so i <= c (or i >= c - 1) for
  // c = ((d + tol - m) / n_axis - lo) / size; with n_axis = 0 the column is in or out whole.
  // Along the columns of the sweep below, m and so c are affine in the column's cell indices
  // (i along a1, j along a2): c = k + bi i + bj j, the half-spaces split by the sign of n_axis.
  struct Affine {
    double k, bi, bj;
  };
  // Padded to a multiple of 4 with bounds that cut nothing (c = +-inf), so that the loops
  // below run in fixed steps of 4.
  struct Cut {
    std::array<Affine, 12> few;
    std::vector<Affine> many;
    Affine* begin = few.data();
    size_t n = 0;
    void reserve(size_t count) {
      if (count + 3 > few.size()) many.resize(count + 3), begin = many.data();
    }
    void push(const Affine& a) { begin[n++] = a; }
    void pad(double neutral) {
      while (n % 4) begin[n++] = {neutral, 0, 0};
    }
  };
  // upper (n_axis > 0: i <= c), lower (n_axis < 0: i >= c - 1; stored as c - 1), flat (n_axis = 0:
  // empty where c < 0), for the columns along a2 (j, per i) and along dom (k, per i and j).
  std::array<Cut, 3> along_a2, along_dom;
  for (Cut& c : along_a2) c.reserve(planes.size());
  for (Cut& c : along_dom) c.reserve(planes.size());
  const Vec3 size = cell_size_;
  for (const HalfSpace& h : planes) {
    const Vec3& n = h.n;
    const double rel = h.d + tol - n.dot(bounds_.lo);  // the half-space relative to the grid's corner
    // m relative to the corner: n_p (i + o_p) size_p + ..., o_p = 1 where n_p < 0 (upper face).
    auto low = [&](int a, double index) { return n[a] * (index + (n[a] > 0 ? 0.0 : 1.0)) * size[a]; };
    auto add = [&](std::array<Cut, 3>& cut, int axis, double fixed, double bi, double bj) {
      const double nz = n[axis];
      if (nz == 0) {
        cut[2].push({rel - fixed, -bi, -bj});
      } else {
        const double inv = 1.0 / (nz * size[axis]);
        const Affine a{(rel - fixed) * inv, -bi * inv, -bj * inv};
        if (nz > 0)
          cut[0].push(a);
        else
          cut[1].push({a.k - 1, a.bi, a.bj});
      }
    };
    // Along a2: i on a1, the box's range on dom (its lowest end under n).
    const double zlow = n[dom] > 0 ? n[dom] * lo[dom] * size[dom] : n[dom] * (hi[dom] + 1) * size[dom];
    add(along_a2, a2, low(a1, 0) + zlow, n[a1] * size[a1], 0);
    add(along_dom, dom, low(a1, 0) + low(a2, 0), n[a1] * size[a1], n[a2] * size[a2]);
  }
  for (std::array<Cut, 3>* cut : {&along_a2, &along_dom})
    (*cut)[0].pad(INFINITY), (*cut)[1].pad(-INFINITY), (*cut)[2].pad(INFINITY);
  // The interval [i0, i1] cut by the half-spaces at (i, j).
  auto narrow = [](const std::array<Cut, 3>& cut, double i, double j, int& i0, int& i1) {
    for (size_t h = 0; h < cut[2].n; ++h) {
      const Affine& a = cut[2].begin[h];
      if (a.k + a.bi * i + a.bj * j < 0) {
        i1 = i0 - 1;
        return;
      }
    }
    double up = INFINITY, down = -INFINITY;  // NaN bounds (degenerate half-spaces) are ignored
    for (size_t h = 0; h < cut[0].n; h += 4)
      for (size_t u = 0; u < 4; ++u) {
        const Affine& a = cut[0].begin[h + u];
        const double c = a.k + a.bi * i + a.bj * j;
        up = c < up ? c : up;
      }
    for (size_t h = 0; h < cut[1].n; h += 4)
      for (size_t u = 0; u < 4; ++u) {
        const Affine& a = cut[1].begin[h + u];
        const double c = a.k + a.bi * i + a.bj * j;
        down = c > down ? c : down;
      }
    // Voxel indices are >= 0, so truncation is floor here (and cheaper than std::floor).
    if (up < double(i1)) i1 = up < double(i0) ? i0 - 1 : int(up);
    if (down > double(i0)) {
      const int t = int(down);
      i0 = down > double(i1) ? i1 + 1 : t + (double(t) < down);
    }
  };
  // The first axis once, from the box's whole cross-section (generic: once per query).
  int i0 = lo[a1], i1 = hi[a1];
  for (const HalfSpace& h : planes) {
    const Vec3& n = h.n;
    double m = n.dot(bounds_.lo);
    for (int a : {a2, dom}) m += n[a] > 0 ? n[a] * lo[a] * size[a] : n[a] * (hi[a] + 1) * size[a];
    const double nz = n[a1], rest = h.d + tol - m;
    if (nz == 0) {
      if (rest < 0) i1 = i0 - 1;
    } else {
      const double c = rest / (nz * size[a1]) + (nz > 0 ? 0.0 : -1.0);
      if (std::isnan(c)) continue;
      if (nz > 0 && c < double(i1))
        i1 = c < double(i0) ? i0 - 1 : int(std::floor(c));
      else if (nz < 0 && c > double(i0))
        i0 = c > double(i1) ? i1 + 1 : int(std::ceil(c));
    }
    if (i0 > i1) return;
  }
  Eigen::Vector3i stride(1, res_.x(), res_.x() * res_.y());
  for (int i = i0; i <= i1; ++i) {
    int j0 = lo[a2], j1 = hi[a2];
    narrow(along_a2, double(i), 0.0, j0, j1);
    for (int j = j0; j <= j1; ++j) {
      int k0 = lo[dom], k1 = hi[dom];
      narrow(along_dom, double(i), double(j), k0, k1);
      const int base = i * stride[a1] + j * stride[a2];
      for (int k = k0; k <= k1; ++k) {
        const int c = base + k * stride[dom];
        if (cell_stamp) {
          uint32_t& cs = (*cell_stamp)[size_t(c)];
          if (cs == query) continue;
          cs = query;
        }
        append_cell(c, stamp, query, out);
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
  // Many polygons: the scene's edges in order, each kept if one of its polygons was listed (the
  // stamps mark them), instead of sorting the lists' edges; the same edges either way.
  if (grid && 8 * polygons.size() > scene.edges.size()) {
    for (EdgeId e = 0; e < EdgeId(scene.edges.size()); ++e)
      for (PolygonId q : scene.edges[size_t(e)].polygons)
        if (stamp[size_t(q)] == query) {
          edges.push_back(e);
          break;
        }
    return;
  }
  for (PolygonId q : polygons)
    for (EdgeId e : scene.polygons[q].edges) edges.push_back(e);
  std::sort(edges.begin(), edges.end());
  edges.erase(std::unique(edges.begin(), edges.end()), edges.end());
}

}  // namespace penumbra

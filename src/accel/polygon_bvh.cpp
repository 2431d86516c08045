#include "accel/polygon_bvh.h"

#include <algorithm>

namespace penumbra {

namespace {
constexpr int kLeafSize = 4;

// Smallest value of n.x over the box (the box's "negative vertex" for the plane).
double box_min_dot(const Bounds3& b, const Vec3& n) {
  double s = 0;
  for (int k = 0; k < 3; ++k) s += n[k] * (n[k] >= 0 ? b.lo[k] : b.hi[k]);
  return s;
}

bool boxes_overlap(const Bounds3& a, const Bounds3& b, double tol) {
  for (int k = 0; k < 3; ++k)
    if (a.lo[k] > b.hi[k] + tol || b.lo[k] > a.hi[k] + tol) return false;
  return true;
}
}  // namespace

PolygonBvh::PolygonBvh(const Scene& scene) : scene_(scene) {
  const int n = static_cast<int>(scene.polygons.size());
  boxes_.resize(n);
  centers_.resize(n);
  order_.resize(n);
  for (int p = 0; p < n; ++p) {
    for (VertexId v : scene.polygons[p].vertices) boxes_[p].extend(scene.vertices[v]);
    centers_[p] = boxes_[p].center();
    order_[p] = p;
  }
  nodes_.reserve(2 * std::max(1, n / kLeafSize) + 1);
  if (n > 0) build(0, n, 0);
}

int PolygonBvh::build(int first, int count, int depth) {
  const int id = static_cast<int>(nodes_.size());
  nodes_.emplace_back();
  Bounds3 box, cbox;
  for (int k = first; k < first + count; ++k) {
    box.extend(boxes_[order_[k]]);
    cbox.extend(centers_[order_[k]]);
  }
  nodes_[id].box = box;
  if (count <= kLeafSize || depth > 60) {
    nodes_[id].first = first;
    nodes_[id].count = count;
    return id;
  }
  const Vec3 d = cbox.diagonal();
  const int axis = (d.x() >= d.y() && d.x() >= d.z()) ? 0 : (d.y() >= d.z() ? 1 : 2);
  const int mid = first + count / 2;
  std::nth_element(order_.begin() + first, order_.begin() + mid, order_.begin() + first + count,
                   [&](PolygonId a, PolygonId b) { return centers_[a][axis] < centers_[b][axis]; });
  const int l = build(first, mid - first, depth + 1);
  const int r = build(mid, first + count - mid, depth + 1);
  nodes_[id].left = l;
  nodes_[id].right = r;
  return id;
}

void PolygonBvh::query(const ConvexRegion& region, double tol, std::vector<PolygonId>& out,
                       PyramidQueryStats* stats) const {
  if (nodes_.empty() || region.box.empty()) return;
  PyramidQueryStats st;
  const size_t out_begin = out.size();
  int stack[128];
  int sp = 0;
  stack[sp++] = 0;
  while (sp > 0) {
    const Node& node = nodes_[stack[--sp]];
    ++st.nodes_visited;
    if (!boxes_overlap(node.box, region.box, tol)) continue;
    bool outside = false;
    for (const auto& pl : region.planes)
      if (box_min_dot(node.box, pl.normal) > pl.offset + tol) {
        outside = true;
        break;
      }
    if (outside) continue;
    if (node.left < 0) {
      for (int k = node.first; k < node.first + node.count; ++k) {
        const PolygonId p = order_[k];
        if (!boxes_overlap(boxes_[p], region.box, tol)) continue;
        ++st.polygons_tested;
        bool out_p = false;
        for (const auto& pl : region.planes) {
          bool all_out = true;
          for (VertexId v : scene_.polygons[p].vertices)
            if (pl.normal.dot(scene_.vertices[v]) <= pl.offset + tol) {
              all_out = false;
              break;
            }
          if (all_out) {
            out_p = true;
            break;
          }
        }
        if (!out_p) out.push_back(p);
      }
    } else {
      stack[sp++] = node.left;
      stack[sp++] = node.right;
    }
  }
  std::sort(out.begin() + out_begin, out.end());
  st.polygons_found = static_cast<long>(out.size() - out_begin);
  if (stats) *stats += st;
}

}  // namespace penumbra

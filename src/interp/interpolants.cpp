#include "interp/interpolants.h"

#include <CGAL/Constrained_Delaunay_triangulation_2.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <tbb/parallel_for.h>
#include <tbb/task_arena.h>

#include <algorithm>
#include <chrono>
#include <cmath>

#include "geometry/predicates.h"

namespace penumbra {
namespace {

using K = CGAL::Exact_predicates_inexact_constructions_kernel;
using Tds = CGAL::Triangulation_data_structure_2<CGAL::Triangulation_vertex_base_2<K>,
                                                 CGAL::Constrained_triangulation_face_base_2<K>>;
// Exact_predicates_tag: constraints may cross (mesh edges meeting rectangle sides); crossing
// points are constructed in double.
using CDT = CGAL::Constrained_Delaunay_triangulation_2<K, Tds, CGAL::Exact_predicates_tag>;

bool in_polygon(const std::vector<Vec2>& pl, const Vec2& q) { return point_in_polygon(pl, q) == PolygonSide::Inside; }

// Does segment ab meet the open rectangle r shrunk by eps (Liang–Barsky)?
bool segment_meets_open_rect(const Vec2& a, const Vec2& b, const Rect2& r, double eps) {
  double t0 = 0, t1 = 1;
  const Vec2 d = b - a;
  const double p[4] = {-d.x(), d.x(), -d.y(), d.y()};
  const double q[4] = {a.x() - (r.lo.x() + eps), (r.hi.x() - eps) - a.x(), a.y() - (r.lo.y() + eps),
                       (r.hi.y() - eps) - a.y()};
  for (int i = 0; i < 4; ++i) {
    if (p[i] == 0) {
      if (q[i] <= 0) return false;
      continue;
    }
    const double t = q[i] / p[i];
    if (p[i] < 0)
      t0 = std::max(t0, t);
    else
      t1 = std::min(t1, t);
    if (t0 >= t1) return false;
  }
  return true;
}

double triangle_area(const Vec2& a, const Vec2& b, const Vec2& c) {
  return 0.5 * std::abs((b - a).x() * (c - a).y() - (b - a).y() * (c - a).x());
}

// Sorted coordinates with near-duplicates (within eps) merged.
void unique_sorted(std::vector<double>& v, double eps) {
  std::sort(v.begin(), v.end());
  std::vector<double> out;
  for (double x : v)
    if (out.empty() || x - out.back() > eps) out.push_back(x);
  v = out;
}

}  // namespace

// Builds the interpolants of one receiver record (single-threaded: the mesh's const queries
// update its visit stamps, so one record is only ever touched by one thread).
class InterpolantBuilder {
 public:
  InterpolantBuilder(const Scene& scene, const ReceiverRecord& rec, const MeshBackprojections& bps,
                     const BackprojectionEvaluator& eval, const InterpolantOptions& o, InterpolantStats& st)
      : scene_(scene),
        rec_(rec),
        m_(*rec.mesh),
        bps_(bps),
        eval_(eval),
        o_(o),
        st_(st),
        full_(full_lists(rec.emitter, scene.emitters[rec.emitter])) {
    full_.canonicalize();
    const Emitter& e = scene.emitters[rec.emitter];
    emitter_n_ = e.normal;
    emitter_d_ = e.offset;
    min_size_ = 1e-4 * scene.bounds().extent();
  }

  ReceiverInterpolant run() {
    ReceiverInterpolant out;
    for (const Vec2& q : m_.outline()) box_.extend(q);
    diag_ = box_.diagonal();
    // Scale: the peak of the unoccluded factor over the receiver's box.
    double peak = 0;
    for (int j = 0; j <= 16; ++j)
      for (int i = 0; i <= 16; ++i)
        peak = std::max(peak, F(&full_, box_.lo + Vec2(i / 16.0 * (box_.hi.x() - box_.lo.x()),
                                                       j / 16.0 * (box_.hi.y() - box_.lo.y()))));
    out.peak_ = peak;
    if (!(peak > 0)) return out;
    tol_ = o_.tolerance * peak;
    ++st_.receivers;

    collect_dark_boxes(out);
    for (const Rect2& r : tensor_cells()) fit_tensor(r, 0, out);
    triangulate_rest(out);
    out.build_lookup();
    return out;
  }

 private:
  // Eq. 1 factor of lists bp at q; 0 behind the emitter plane (the estimators skip those points).
  // The visible part of the emitter is a part of it, so 0 <= F <= F(whole emitter): values
  // outside (rounding in ill-conditioned elements) are clamped, lest one node spoil a triangle.
  double F(const FaceBackprojection* bp, const Vec2& q) {
    ++st_.exact_evaluations;
    const Vec3 P = m_.frame().to_3d(q);
    if (!bp || emitter_n_.dot(P) <= emitter_d_) return 0.0;
    const double f = eval_.factor(*bp, P, rec_.normal, scratch_);
    if (bp == &full_) return f;
    return std::clamp(f, 0.0, eval_.factor(full_, P, rec_.normal, scratch_));
  }
  bool lit_by_whole_emitter(FaceHandle f) const {
    const FaceBackprojection* bp = bps_.of(m_, f);
    return m_.face_class(f) == FaceClass::Light && bp && *bp == full_;
  }
  // Penumbral group boxes (Fig. 10a) and boxes of every other face not lit by the whole emitter.
  void collect_dark_boxes(ReceiverInterpolant& out) {
    std::vector<Box2> groups;
    for (FaceHandle f : m_.bounded_faces()) {
      if (lit_by_whole_emitter(f)) continue;
      Box2 b;
      for (const auto& loop : m_.boundary_polylines(f, 8))
        for (const Vec2& q : loop) b.extend(q);
      const int g = size_t(f.i) < rec_.penumbral_group.size() ? rec_.penumbral_group[f.i] : -1;
      if (g >= 0) {
        if (size_t(g) >= groups.size()) groups.resize(size_t(g) + 1);
        groups[g].extend(b.lo), groups[g].extend(b.hi);
      } else {
        dark_.push_back({b.lo, b.hi});
      }
    }
    for (const Box2& b : groups)
      if (b.lo.x() <= b.hi.x()) out.group_boxes_.push_back({b.lo, b.hi}), dark_.push_back({b.lo, b.hi});
    st_.penumbral_groups += long(out.group_boxes_.size());
  }

  // The trace of the emitter plane on the receiver plane, as a x + b y = c in the frame (or false).
  bool emitter_trace(Vec2& ab, double& c) const {
    const ReceiverFrame& fr = m_.frame();
    ab = Vec2(emitter_n_.dot(fr.u), emitter_n_.dot(fr.v));
    c = emitter_d_ - emitter_n_.dot(fr.origin);
    return ab.norm() > 1e-12;
  }
  // Side of the emitter plane (+1 in front) at q, 0 within eps.
  int emitter_side(const Vec2& q) const {
    const double h = emitter_n_.dot(m_.frame().to_3d(q)) - emitter_d_;
    return h > 1e-9 * diag_ ? 1 : (h < -1e-9 * diag_ ? -1 : 0);
  }

  std::vector<Rect2> tensor_cells() {
    const double eps = 1e-9 * diag_;
    std::vector<double> xs = {box_.lo.x(), box_.hi.x()}, ys = {box_.lo.y(), box_.hi.y()};
    auto clampx = [&](double x) { return std::clamp(x, box_.lo.x(), box_.hi.x()); };
    auto clampy = [&](double y) { return std::clamp(y, box_.lo.y(), box_.hi.y()); };
    for (const Rect2& d : dark_) {
      xs.push_back(clampx(d.lo.x())), xs.push_back(clampx(d.hi.x()));
      ys.push_back(clampy(d.lo.y())), ys.push_back(clampy(d.hi.y()));
    }
    Vec2 ab;
    double c;
    if (emitter_trace(ab, c)) {  // an axis-parallel trace becomes a grid line
      if (std::abs(ab.y()) < 1e-12 * ab.norm()) xs.push_back(clampx(c / ab.x()));
      if (std::abs(ab.x()) < 1e-12 * ab.norm()) ys.push_back(clampy(c / ab.y()));
    }
    unique_sorted(xs, 1e-7 * diag_);
    unique_sorted(ys, 1e-7 * diag_);
    const int nx = int(xs.size()) - 1, ny = int(ys.size()) - 1;
    std::vector<char> ok(size_t(std::max(nx, 0)) * std::max(ny, 0), 0);
    const auto& ol = m_.outline();
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i) {
        const Rect2 cell{{xs[i], ys[j]}, {xs[i + 1], ys[j + 1]}};
        bool good = true;
        for (const Rect2& d : dark_)
          if (d.lo.x() < cell.hi.x() - eps && d.hi.x() > cell.lo.x() + eps && d.lo.y() < cell.hi.y() - eps &&
              d.hi.y() > cell.lo.y() + eps) {
            good = false;
            break;
          }
        const Vec2 corners[4] = {cell.lo, {cell.hi.x(), cell.lo.y()}, cell.hi, {cell.lo.x(), cell.hi.y()}};
        // Inside the outline: corners inside (nudged in) and no outline edge through the cell.
        for (int k = 0; good && k < 4; ++k) good = in_polygon(ol, corners[k] + 1e-6 * (cell.centre() - corners[k]));
        for (size_t k = 0, l = ol.size() - 1; good && k < ol.size(); l = k++)
          good = !segment_meets_open_rect(ol[l], ol[k], cell, eps);
        // Wholly on one side of the emitter plane.
        int side = 0;
        for (int k = 0; good && k < 4; ++k) {
          const int s = emitter_side(corners[k]);
          if (s && side && s != side) good = false;
          if (s) side = s;
        }
        // 1 in front of the emitter, 2 behind: cells are merged only with their own kind.
        ok[size_t(j) * nx + i] = good ? (side >= 0 ? 1 : 2) : 0;
      }
    // Merge: runs along x in each row, then equal runs in consecutive rows.
    struct Run {
      int i0, i1, j0, j1;
      char kind;
    };
    std::vector<Run> open, done;
    for (int j = 0; j < ny; ++j) {
      std::vector<Run> row;
      for (int i = 0; i < nx;) {
        if (!ok[size_t(j) * nx + i]) {
          ++i;
          continue;
        }
        const char kind = ok[size_t(j) * nx + i];
        int k = i;
        while (k < nx && ok[size_t(j) * nx + k] == kind) ++k;
        row.push_back({i, k, j, j + 1, kind});
        i = k;
      }
      std::vector<Run> next;
      for (Run r : row) {
        auto it = std::find_if(open.begin(), open.end(),
                               [&](const Run& o) { return o.i0 == r.i0 && o.i1 == r.i1 && o.kind == r.kind; });
        if (it != open.end()) {
          r.j0 = it->j0;
          open.erase(it);
        }
        next.push_back(r);
      }
      for (const Run& o : open) done.push_back(o);
      open = next;
    }
    for (const Run& o : open) done.push_back(o);
    std::vector<Rect2> rects;
    for (const Run& r : done) rects.push_back({{xs[r.i0], ys[r.j0]}, {xs[r.i1], ys[r.j1]}});
    std::sort(rects.begin(), rects.end(), [](const Rect2& a, const Rect2& b) {
      return std::make_pair(a.lo.y(), a.lo.x()) < std::make_pair(b.lo.y(), b.lo.x());
    });
    return rects;
  }

  // [DrFi93]: the lowest degree whose error at the check points is under half the tolerance.
  void fit_tensor(const Rect2& r, int depth, ReceiverInterpolant& out) {
    auto f = [&](const Vec2& q) { return F(&full_, q); };
    std::vector<Vec2> checks;
    std::vector<double> exact;
    for (int j = 0; j < 10; ++j)
      for (int i = 0; i < 10; ++i) {
        checks.push_back(r.lo + Vec2((i + 0.5) / 10 * r.size().x(), (j + 0.5) / 10 * r.size().y()));
        exact.push_back(f(checks.back()));
      }
    TensorInterpolant t;
    for (int n = 1; n <= o_.max_tensor_degree; ++n) {
      t = TensorInterpolant(r, n, f);
      double err = 0;
      for (size_t k = 0; k < checks.size(); ++k) err = std::max(err, std::abs(t(checks[k]) - exact[k]));
      // And between the nodes, where an interpolant's error peaks.
      const std::vector<double> xs = TensorInterpolant::nodes(r.lo.x(), r.hi.x(), n),
                                ys = TensorInterpolant::nodes(r.lo.y(), r.hi.y(), n);
      for (int j = 0; j < n && err <= 0.5 * tol_; ++j)
        for (int i = 0; i < n && err <= 0.5 * tol_; ++i) {
          const Vec2 q(0.5 * (xs[i] + xs[i + 1]), 0.5 * (ys[j] + ys[j + 1]));
          err = std::max(err, std::abs(t(q) - f(q)));
        }
      if (err <= 0.5 * tol_) return accept_tensor(std::move(t), out);
    }
    if (depth >= o_.max_depth) {
      ++st_.tensor_over_tolerance;
      return accept_tensor(std::move(t), out);
    }
    Rect2 a = r, b = r;
    if (r.size().x() >= r.size().y())
      a.hi.x() = b.lo.x() = r.centre().x();
    else
      a.hi.y() = b.lo.y() = r.centre().y();
    fit_tensor(a, depth + 1, out);
    fit_tensor(b, depth + 1, out);
  }
  void accept_tensor(TensorInterpolant t, ReceiverInterpolant& out) {
    ++st_.tensor_domains;
    ++st_.tensor_degrees[t.degree()];
    st_.tensor_area += t.domain().size().x() * t.domain().size().y();
    out.tensor_.push_back(std::move(t));
  }

  bool in_tensor(const Vec2& q, const ReceiverInterpolant& out) const {
    for (const TensorInterpolant& t : out.tensor_)
      if (t.domain().contains(q, 0)) return true;
    return false;
  }

  // A curve as a polyline whose chords stay within the chord tolerance of it.
  std::vector<Vec2> polygonize(const Curve& c) const {
    std::vector<Vec2> pts;
    if (c.is_segment()) return {c.source(), c.target()};
    const double tol = o_.chord_tolerance * diag_;
    for (int n = 4;; n *= 2) {
      pts.clear();
      c.polyline(pts, n);
      double dev = 0;
      for (int i = 0; i < n; ++i) dev = std::max(dev, (c.point_at((i + 0.5) / n) - 0.5 * (pts[i] + pts[i + 1])).norm());
      if (dev <= tol || n >= 1024) return pts;
    }
  }

  void triangulate_rest(ReceiverInterpolant& out) {
    double covered = 0;
    for (const TensorInterpolant& t : out.tensor_) covered += t.domain().size().x() * t.domain().size().y();
    double outline_area = 0;
    const auto& ol = m_.outline();
    for (size_t k = 0, l = ol.size() - 1; k < ol.size(); l = k++)
      outline_area += ol[l].x() * ol[k].y() - ol[k].x() * ol[l].y();
    outline_area = 0.5 * std::abs(outline_area);
    if (covered >= outline_area * (1 - 1e-9)) return;

    CDT cdt;
    auto pt = [](const Vec2& q) { return K::Point_2(q.x(), q.y()); };
    auto constrain = [&](const Vec2& a, const Vec2& b) {
      if ((a - b).norm() > 1e-12 * diag_) cdt.insert_constraint(pt(a), pt(b));
    };
    for (int e = 0; e < m_.num_edges(); ++e) {
      const Curve& c = m_.curve(EdgeHandle(e));
      const Box2 cb = c.bbox();
      bool inside_tensor = false;
      for (const TensorInterpolant& t : out.tensor_)
        if (t.domain().contains(cb.lo, -1e-9 * diag_) && t.domain().contains(cb.hi, -1e-9 * diag_))
          inside_tensor = true;
      if (inside_tensor) continue;
      const std::vector<Vec2> pl = polygonize(c);
      for (size_t i = 0; i + 1 < pl.size(); ++i) constrain(pl[i], pl[i + 1]);
    }
    for (const TensorInterpolant& t : out.tensor_) {
      const Rect2& r = t.domain();
      const Vec2 c[4] = {r.lo, {r.hi.x(), r.lo.y()}, r.hi, {r.lo.x(), r.hi.y()}};
      for (int k = 0; k < 4; ++k) constrain(c[k], c[(k + 1) % 4]);
    }
    Vec2 ab;
    double cc;
    if (emitter_trace(ab, cc)) {  // where F drops to 0: keep triangles on one side of it
      const Vec2 p0 = ab * (cc / ab.squaredNorm()), dir(-ab.y(), ab.x());
      const Vec2 d = dir.normalized();
      const Vec2 mid = 0.5 * (box_.lo + box_.hi);
      const double reach = (mid - p0).norm() + diag_;
      const Vec2 a = p0 + ((mid - p0).dot(d) - reach) * d, b = p0 + ((mid - p0).dot(d) + reach) * d;
      // Only when it crosses the receiver's box.
      if (segment_meets_open_rect(a, b, {box_.lo, box_.hi}, 0)) constrain(a, b);
    }
    FaceHandle hint;
    for (auto fit = cdt.finite_faces_begin(); fit != cdt.finite_faces_end(); ++fit) {
      Vec2 v[3];
      for (int k = 0; k < 3; ++k) v[k] = Vec2(fit->vertex(k)->point().x(), fit->vertex(k)->point().y());
      if (triangle_area(v[0], v[1], v[2]) < 1e-14 * diag_ * diag_) continue;
      const Vec2 c = (v[0] + v[1] + v[2]) / 3.0;
      if (!in_polygon(ol, c) || in_tensor(c, out)) continue;
      const FaceHandle f = face_at(c, hint);
      if (!f) continue;
      hint = f;
      ++st_.base_triangles;
      refine(v[0], v[1], v[2], f, 0, out);
    }
  }

  FaceHandle face_at(const Vec2& q, FaceHandle hint) const {
    const LocateResult r = m_.locate(q, hint);
    FaceHandle f = r.face;
    if (r.kind == LocateResult::Kind::Edge) {
      f = m_.face(r.halfedge);
      if (f == m_.unbounded_face()) f = m_.neighbour(r.halfedge);
    } else if (r.kind == LocateResult::Kind::Vertex) {
      const HalfedgeHandle h = m_.out_halfedge(r.vertex);
      if (!h) return FaceHandle();
      f = m_.face(h);
      if (f == m_.unbounded_face()) f = m_.neighbour(h);
    }
    return f == m_.unbounded_face() ? FaceHandle() : f;
  }

  // Splits until the error is under half the tolerance. It stops early where splitting does not
  // pay: a smooth F loses a factor ~8 of quadratic error per halving, so a split that does not
  // even halve it (from depth 2 on, past the pre-asymptotic steps) meets a function the lists do
  // not give smoothly (rounding noise of ill-conditioned elements), and triangles below 1e-4 of
  // the scene size are not split either.
  void refine(const Vec2& a, const Vec2& b, const Vec2& c, FaceHandle f, int depth, ReceiverInterpolant& out,
              double parent_err = INFINITY) {
    const FaceBackprojection* bp = bps_.of(m_, f);
    auto fn = [&](const Vec2& q) { return F(bp, q); };
    QuadraticTriangle q(a, b, c, fn);
    // Check points: the centroid, and two rings of three between it and the corners / edges.
    static constexpr double kChecks[7][3] = {
        {1 / 3., 1 / 3., 1 / 3.},   {2 / 3., 1 / 6., 1 / 6.},   {1 / 6., 2 / 3., 1 / 6.},  {1 / 6., 1 / 6., 2 / 3.},
        {1 / 6., 5 / 12., 5 / 12.}, {5 / 12., 1 / 6., 5 / 12.}, {5 / 12., 5 / 12., 1 / 6.}};
    double err = 0;
    for (const auto& w : kChecks) {
      const Vec2 p = w[0] * a + w[1] * b + w[2] * c;
      err = std::max(err, std::abs(q(p) - fn(p)));
    }
    const double longest = std::max({(b - a).norm(), (c - b).norm(), (a - c).norm()});
    const bool stalled = depth >= 2 && err > 0.5 * parent_err;
    if (err <= 0.5 * tol_ || depth >= o_.max_depth || stalled || longest < min_size_) {
      if (err > 0.5 * tol_) ++st_.quadratic_over_tolerance;
      ++st_.quadratic_triangles;
      st_.quadratic_area += q.area();
      out.triangles_.push_back({q, f.i});
      return;
    }
    const Vec2 ab = 0.5 * (a + b), bc = 0.5 * (b + c), ca = 0.5 * (c + a);
    refine(a, ab, ca, f, depth + 1, out, err);
    refine(ab, b, bc, f, depth + 1, out, err);
    refine(ca, bc, c, f, depth + 1, out, err);
    refine(ab, bc, ca, f, depth + 1, out, err);
  }

  const Scene& scene_;
  const ReceiverRecord& rec_;
  const ReceiverMesh& m_;
  const MeshBackprojections& bps_;
  const BackprojectionEvaluator& eval_;
  const InterpolantOptions& o_;
  InterpolantStats& st_;
  FaceBackprojection full_;
  Vec3 emitter_n_;
  double emitter_d_ = 0;
  Box2 box_;
  double diag_ = 1, tol_ = 0, min_size_ = 0;
  std::vector<Rect2> dark_;
  BpScratch scratch_;
};

void ReceiverInterpolant::build_lookup() {
  if (triangles_.empty()) return;
  Box2 b;
  for (const Triangle& t : triangles_)
    for (int k = 0; k < 3; ++k) b.extend(t.q.corner(k));
  box_ = {b.lo, b.hi};
  const int n = std::clamp(int(std::sqrt(double(triangles_.size()) / 2)), 1, 256);
  nx_ = ny_ = n;
  cells_.assign(size_t(n) * n, {});
  const Vec2 s = box_.size();
  auto cell = [&](double v, double lo, double w) { return std::clamp(int(w > 0 ? (v - lo) / w * n : 0), 0, n - 1); };
  for (size_t i = 0; i < triangles_.size(); ++i) {
    Box2 tb;
    for (int k = 0; k < 3; ++k) tb.extend(triangles_[i].q.corner(k));
    const int x0 = cell(tb.lo.x(), box_.lo.x(), s.x()), x1 = cell(tb.hi.x(), box_.lo.x(), s.x());
    const int y0 = cell(tb.lo.y(), box_.lo.y(), s.y()), y1 = cell(tb.hi.y(), box_.lo.y(), s.y());
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x) cells_[size_t(y) * n + x].push_back(int(i));
  }
}

double ReceiverInterpolant::factor(const Vec2& q) const {
  for (const TensorInterpolant& t : tensor_)
    if (t.domain().contains(q, 0)) return t(q);
  if (!triangles_.empty()) {
    const Vec2 s = box_.size();
    const int x = std::clamp(int(s.x() > 0 ? (q.x() - box_.lo.x()) / s.x() * nx_ : 0), 0, nx_ - 1);
    const int y = std::clamp(int(s.y() > 0 ? (q.y() - box_.lo.y()) / s.y() * ny_ : 0), 0, ny_ - 1);
    int best = -1;
    double best_min = -INFINITY;
    for (int i : cells_[size_t(y) * nx_ + x]) {
      const auto l = triangles_[i].q.barycentric(q);
      const double mn = std::min({l[0], l[1], l[2]});
      if (mn >= 0) return triangles_[i].q(q);
      if (mn > best_min) best_min = mn, best = i;
    }
    if (best >= 0) return triangles_[best].q(q);
  }
  // A rounding error outside every domain: the nearest rectangle, evaluated there.
  double best_d = INFINITY;
  const TensorInterpolant* best = nullptr;
  Vec2 at = q;
  for (const TensorInterpolant& t : tensor_) {
    const Vec2 c = q.cwiseMax(t.domain().lo).cwiseMin(t.domain().hi);
    if ((c - q).norm() < best_d) best_d = (c - q).norm(), best = &t, at = c;
  }
  if (best) return (*best)(at);
  return 0.0;
}

InterpolantSet InterpolantSet::build(const DiscontinuityMesh& dm, const MeshBackprojections& bps,
                                     const InterpolantOptions& o, InterpolantStats* stats) {
  const auto t0 = std::chrono::steady_clock::now();
  InterpolantSet set;
  set.dm_ = &dm;
  const auto& recs = dm.receivers();
  set.receivers_.resize(recs.size());
  std::vector<InterpolantStats> per(recs.size());
  const BackprojectionEvaluator eval(dm.scene());
  tbb::task_arena arena(o.threads > 0 ? o.threads : tbb::task_arena::automatic);
  arena.execute([&] {
    tbb::parallel_for(size_t(0), recs.size(), [&](size_t i) {
      set.receivers_[i] = InterpolantBuilder(dm.scene(), recs[i], bps, eval, o, per[i]).run();
    });
  });
  if (stats) {
    InterpolantStats s;
    for (const InterpolantStats& p : per) {  // summed in record order: deterministic
      s.receivers += p.receivers;
      s.penumbral_groups += p.penumbral_groups;
      s.tensor_domains += p.tensor_domains;
      s.tensor_over_tolerance += p.tensor_over_tolerance;
      for (const auto& [d, n] : p.tensor_degrees) s.tensor_degrees[d] += n;
      s.base_triangles += p.base_triangles;
      s.quadratic_triangles += p.quadratic_triangles;
      s.quadratic_over_tolerance += p.quadratic_over_tolerance;
      s.exact_evaluations += p.exact_evaluations;
      s.tensor_area += p.tensor_area;
      s.quadratic_area += p.quadratic_area;
    }
    s.time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    *stats = s;
  }
  return set;
}

RGB InterpolantSet::irradiance(PolygonId polygon, const Vec3& p, const Vec3& n) const {
  RGB e = RGB::Zero();
  const Scene& scene = dm_->scene();
  for (EmitterId k = 0; k < EmitterId(scene.emitters.size()); ++k) {
    const ReceiverRecord* rec = dm_->find(polygon, k);
    if (!rec || rec->normal.dot(n) <= 0) continue;
    const Emitter& em = scene.emitters[k];
    if (em.normal.dot(p) <= em.offset) continue;
    e += em.radiance * of(*rec).factor(rec->mesh->frame().to_2d(p));
  }
  return e;
}

}  // namespace penumbra

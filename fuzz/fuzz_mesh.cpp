// libFuzzer target: insertion into the receiver mesh (mesh/receiver_mesh.cpp, mesh/curve.cpp)
// of random, often degenerate, segments and conic arcs (§3.1), with validate_changes() after every
// insertion and validate() at the end. The bytes choose a receiver outline, its scale
// (1e-6 .. 1e6) and offset (up to 1e4 times its size from the origin; conics only within 10
// sizes, not in the sliver), then up to 48 curves: segments between lattice points (so collinear,
// coincident, T-junction and through-vertex cases are common), existing vertices, points a hair
// off the lattice, pieces of existing edges' supports; ellipses, parabolas and hyperbolas split
// into x-monotone arcs; conic arcs between two points of an ellipse. Findings: validation
// failing, any exception, face areas not summing to the receiver's area, a face's interior point
// not locating back to it, sanitizer reports. PENUMBRA_FUZZ_VALIDATE=full runs validate() after
// every insertion instead (the rate before validate_changes()), =both runs both and makes any
// disagreement a finding (as the replay test always does).
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <functional>
#include <string>
#include <vector>

#include "fuzz_support.h"
#include "mesh/receiver_mesh.h"

using namespace penumbra;
using penumbra::fuzz::finding;

namespace {

struct Bytes {
  const uint8_t* p;
  size_t n;
  uint8_t u8() { return n ? (--n, *p++) : 0; }
  double unit() { return (u8() << 8 | u8()) / 65535.0; }  // [0, 1], 16 bits
  bool empty() const { return n == 0; }
};

std::vector<Vec2> outline(int kind) {
  switch (kind % 5) {
    case 0:
      return {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
    case 1:
      return {{0, 0}, {1, 0}, {0.3, 0.9}};
    case 2:
      return {{0, 0}, {1, 0}, {1, 0.4}, {0.4, 0.4}, {0.4, 1}, {0, 1}};  // L: non-convex
    case 3:
      return {{0, 0}, {1, 0}, {1, 1e-6}, {0, 1e-6}};  // sliver, aspect 1e-6
    default: {
      std::vector<Vec2> v;
      for (int i = 0; i < 7; ++i)
        v.push_back({0.5 + 0.5 * std::cos(0.2 + 2 * M_PI * i / 7), 0.5 + 0.5 * std::sin(0.2 + 2 * M_PI * i / 7)});
      return v;
    }
  }
}

}  // namespace

// Which validation runs after each insertion (validate() always runs at the end).
enum class StepValidation { Changes, Full, Both };
// Called after each insertion, before its validation (the replay test corrupts the mesh there).
using MeshStepHook = std::function<void(ReceiverMesh&, int step)>;

// segments_only: the campaign on the exact, segment-only part (PENUMBRA_FUZZ_SEGMENTS=1 under
// libFuzzer; its findings are kept in fuzz_inputs/fuzz_mesh_segments/).
int fuzz_mesh_run(const uint8_t* data, size_t size, bool segments_only, StepValidation how = StepValidation::Both,
                  const MeshStepHook& after_insert = {}) {
  Bytes in{data, size};
  const int kind = in.u8();
  const double scale = std::pow(10.0, int(in.u8() % 13) - 6);
  const uint8_t off = in.u8();
  const Vec2 offset = off % 4 == 0 ? Vec2(0, 0)
                                   : Vec2(std::pow(10.0, off % 5) * scale * (off & 16 ? -1 : 1),
                                          std::pow(10.0, off % 5) * scale * (off & 32 ? 3 : -2));
  auto X = [&](const Vec2& p) -> Vec2 { return offset + scale * p; };
  std::vector<Vec2> ol = outline(kind);
  const double ysq = kind % 5 == 3 ? 1e-6 : 1.0;  // lattice height follows the sliver
  for (Vec2& p : ol) p = X(p);
  ReceiverMesh::Options opt;
  opt.validate_each_insert = false;  // validated below, with the curve in the message
  ReceiverMesh m(ol, opt);
  // PENUMBRA_FUZZ_TRACE=1 prints the outline and every curve (to turn a finding into a test).
  static const bool trace = std::getenv("PENUMBRA_FUZZ_TRACE") != nullptr;
  if (trace)
    for (const Vec2& p : ol) std::fprintf(stderr, "outline (%.17g, %.17g)\n", p.x(), p.y());

  auto point = [&]() -> Vec2 {
    const uint8_t k = in.u8();
    switch (k % 4) {
      case 0:
      case 1: {  // lattice over the outline's box and a margin: many exact coincidences
        const uint8_t g = in.u8();
        return X(Vec2((int(g & 15) - 2) / 11.0, ysq * (int(g >> 4) - 2) / 11.0));
      }
      case 2: {  // an existing vertex, sometimes a hair off it
        const Vec2 v = m.point(VertexHandle(int(in.u8()) % m.num_vertices()));
        const int e = int(in.u8() % 8);
        return e < 4 ? v : v + scale * std::pow(10.0, -8.0 - e) * Vec2(1, (k & 8) ? -1 : 1);
      }
      default:  // anywhere, including well outside the receiver
        return X(Vec2(-1.5 + 4 * in.unit(), ysq * (-1.5 + 4 * in.unit())));
    }
  };

  std::vector<Curve> curves;
  const Vec2 lo = X(Vec2(-0.5, -0.5 * ysq)), hi = X(Vec2(1.5, 1.5 * ysq));
  for (int step = 0; step < 48 && !in.empty(); ++step) {
    curves.clear();
    const uint8_t op = in.u8();
    // Conics are kept as coefficients in the mesh's coordinates, so a conic much smaller than
    // its distance from the origin is ill-conditioned: its discriminant's values drown in the
    // rounding of its terms (a 1e-9 ellipse 3e-3 away, or any conic fitting a 1e-6 sliver
    // 0.27 along it, broke validate(); see ARCHITECTURE.md, mesh/ robustness policy). The
    // pipeline puts each receiver's frame origin at one of its vertices, and EEE conics are
    // not computed yet. Far receivers and the sliver get segments only (exact anywhere).
    const bool far = segments_only || kind % 5 == 3 || offset.norm() > 10 * scale;
    switch (far && op % 6 >= 3 ? 0 : op % 6) {
      case 0:
      case 1: {
        const Vec2 a = point(), b = point();
        curves.push_back(Curve::segment(a, b));
        break;
      }
      case 2: {  // on the support of an existing edge: overlaps, extensions, repeats
        const Curve& c = m.curve(EdgeHandle(int(in.u8()) % m.num_edges()));
        const double s = (int(in.u8() % 9) - 2) / 4.0, t = (int(in.u8() % 9) - 2) / 4.0;
        if (c.is_segment())
          curves.push_back(
              Curve::segment(c.source() + s * (c.target() - c.source()), c.source() + t * (c.target() - c.source())));
        break;
      }
      case 3: {  // ellipse
        const Vec2 c = point();
        const double rx = scale * (0.01 + in.unit()), ry = scale * (0.01 + in.unit());
        const Conic q = Conic::ellipse(c, rx, ry, (op & 64) ? 0.0 : 3.2 * in.unit());
        for (const Curve& a : x_monotone_arcs(q, lo, hi)) curves.push_back(a);
        break;
      }
      case 4: {  // parabola y = x^2 / 4 or hyperbola x^2 - y^2 = 0.02, rotated and moved
        const Conic base = (op & 64) ? Conic{1, 0, 0, 0, -4 * scale, 0} : Conic{1, 0, -1, 0, 0, -0.02 * scale * scale};
        const Conic q = base.transformed(3.2 * in.unit(), point());
        for (const Curve& a : x_monotone_arcs(q, lo, hi)) curves.push_back(a);
        break;
      }
      default: {  // the part of an ellipse between two of its points that passes a third
        const Vec2 c = point();
        const double rx = scale * (0.05 + in.unit()), ry = scale * (0.05 + in.unit()), ang = 3.2 * in.unit();
        const Conic q = Conic::ellipse(c, rx, ry, ang);
        auto at = [&](double t) {
          const Vec2 l(rx * std::cos(t), ry * std::sin(t));
          return Vec2(c.x() + std::cos(ang) * l.x() - std::sin(ang) * l.y(),
                      c.y() + std::sin(ang) * l.x() + std::cos(ang) * l.y());
        };
        const double t0 = 6.3 * in.unit(), t1 = 6.3 * in.unit(), tm = 6.3 * in.unit();
        for (const Curve& a : conic_arc_between(q, at(t0), at(t1), at(tm), lo, hi)) curves.push_back(a);
        break;
      }
    }
    for (size_t i = 0; i < curves.size(); ++i) {
      if (trace) {
        const Curve& c = curves[i];
        std::fprintf(stderr, "step %d: %s (%.17g, %.17g) -> (%.17g, %.17g)", step, c.is_arc() ? "arc" : "segment",
                     c.source().x(), c.source().y(), c.target().x(), c.target().y());
        if (c.is_arc())
          std::fprintf(stderr, " conic %.17g %.17g %.17g %.17g %.17g %.17g branch %d", c.conic().a, c.conic().b,
                       c.conic().c, c.conic().d, c.conic().e, c.conic().f, c.branch());
        std::fprintf(stderr, "\n");
      }
      Generator g;
      g.type = curves[i].is_arc() ? SurfaceType::EEE : SurfaceType::EmitterVertexEdge;
      g.surface = step;
      try {
        m.insert(curves[i], g, m.last_hint());
      } catch (const std::exception& e) { finding("step " + std::to_string(step) + ": insert threw: " + e.what()); }
      if (after_insert) after_insert(m, step);
      // What the insertion changed, after each (the same answer as validate() on a mesh that
      // was valid before it), and the whole mesh once at the end.
      const std::string err = how == StepValidation::Full ? m.validate() : m.validate_changes();
      if (!err.empty()) finding("step " + std::to_string(step) + ": invalid mesh after insert: " + err);
      if (how == StepValidation::Both)
        if (const std::string full = m.validate(); !full.empty())
          finding("step " + std::to_string(step) + ": validate_changes() passed a mesh validate() rejects: " + full);
    }
  }
  if (const std::string err = m.validate(); !err.empty()) finding("invalid mesh at the end: " + err);
  // The faces tile the receiver, and each face's interior point is inside it.
  double total = 0, outline_area = 0;
  for (size_t i = 0; i < ol.size(); ++i) {
    const Vec2 a = ol[i] - ol[0], b = ol[(i + 1) % ol.size()] - ol[0];
    outline_area += 0.5 * (a.x() * b.y() - a.y() * b.x());
  }
  for (FaceHandle f : m.bounded_faces()) total += m.area(f);
  // Areas are integrals of y dx in the mesh's coordinates: far from the origin they lose
  // digits in proportion to the offset (the meshing pipeline puts each receiver's frame origin
  // at one of its vertices, so there the offset is at most the receiver's size).
  const double diag = (hi - lo).norm() / 2, reach = diag + offset.norm();
  const double area_tol = 1e-9 * outline_area + 1e-14 * double(m.num_edges()) * diag * reach;
  if (!(std::abs(total - outline_area) <= area_tol))
    finding("face areas sum to " + std::to_string(total / outline_area) + " of the receiver's");
  // A face thinner than the snap distance everywhere (area <= 2 eps x perimeter) has no point
  // farther than eps from its boundary: there locate() rightly answers "on an edge".
  auto thin = [&](FaceHandle f) {
    double perimeter = 0;
    for (const auto& loop : m.boundary_polylines(f, 8))
      for (size_t i = 0; i < loop.size(); ++i) perimeter += (loop[(i + 1) % loop.size()] - loop[i]).norm();
    return m.area(f) <= 2 * m.snap_tolerance() * perimeter;
  };
  for (FaceHandle f : m.bounded_faces()) {
    const LocateResult r = m.locate(m.interior_point(f));
    if (r.kind != LocateResult::Kind::Face && thin(f)) continue;
    if (r.kind != LocateResult::Kind::Face || r.face != f)
      finding("interior point of face " + std::to_string(f.i) + " does not locate back to it (" +
              (r.kind == LocateResult::Kind::Face   ? "face " + std::to_string(r.face.i)
               : r.kind == LocateResult::Kind::Edge ? std::string("on an edge")
                                                    : std::string("on a vertex")) +
              ", area " + std::to_string(m.area(f) / outline_area) + " of the receiver's)");
  }
  return 0;
}

int fuzz_mesh_one(const uint8_t* data, size_t size) { return fuzz_mesh_run(data, size, false); }
int fuzz_mesh_segments_one(const uint8_t* data, size_t size) { return fuzz_mesh_run(data, size, true); }

#ifndef PENUMBRA_FUZZ_REPLAY
extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const bool segments_only = std::getenv("PENUMBRA_FUZZ_SEGMENTS") != nullptr;
  static const StepValidation how = [] {
    const char* v = std::getenv("PENUMBRA_FUZZ_VALIDATE");
    if (v && std::strcmp(v, "full") == 0) return StepValidation::Full;
    if (v && std::strcmp(v, "both") == 0) return StepValidation::Both;
    return StepValidation::Changes;
  }();
  return fuzz::run_input(data, size,
                         [&](const uint8_t* d, size_t n) { return fuzz_mesh_run(d, n, segments_only, how); });
}
#endif

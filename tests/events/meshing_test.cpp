// Discontinuity meshing: D0 contact lines, the emitter plane's trace and emitter EV surfaces cast
// through the voxel grid; the light/penumbra/umbra classes read from the (incremental)
// backprojections. Oracles: hand-derived face counts, the wedge planes themselves, the exact
// explicit backprojection at random points of every face, and the NoGrid path.
#include <gtest/gtest.h>

#include <cmath>
#include <map>

#include "accel/ray_tracer.h"
#include "backprojection/classify.h"
#include "backprojection/explicit.h"
#include "backprojection/incremental.h"
#include "events/discontinuity_mesh.h"
#include "scene/builder.h"
#include "scene/builtin.h"
#include "util/random.h"

namespace penumbra {
namespace {

std::vector<Vec3> quad_xy(double x0, double y0, double x1, double y1, double z, bool up) {
  if (up) return {{x0, y0, z}, {x1, y0, z}, {x1, y1, z}, {x0, y1, z}};
  return {{x0, y0, z}, {x0, y1, z}, {x1, y1, z}, {x1, y0, z}};
}

// Floor z = 0, square light [0,1]^2 at z = 2 facing down.
SceneBuilder floor_and_light(const std::string& name) {
  SceneBuilder b(name);
  const ObjectId floor = b.add_object("floor", RGB::Constant(0.8), false);
  b.add_polygon(floor, quad_xy(-6, -6, 7, 7, 0, true), "floor");
  b.add_emitter("light", quad_xy(0, 0, 1, 1, 2, false), RGB::Constant(10), "light");
  return b;
}

struct Meshed {
  Scene scene;
  std::unique_ptr<RayTracer> tracer;
  DiscontinuityMesh mesh;
  MeshingStats stats;
  BackprojectionStats bp_stats;  // and the classes
  MeshBackprojections bps;
};

std::unique_ptr<Meshed> mesh_scene(Scene scene, bool grid = true) {
  auto m = std::make_unique<Meshed>();
  m->scene = std::move(scene);
  m->tracer = std::make_unique<RayTracer>(m->scene);
  MeshingOptions o;
  o.use_grid = grid;
  m->mesh = build_discontinuity_mesh(m->scene, o, &m->stats);
  m->bps = compute_backprojections(m->mesh, *m->tracer, BpMethod::Incremental, 0, &m->bp_stats);
  return m;
}

std::map<FaceClass, int> classes(const ReceiverMesh& m) {
  std::map<FaceClass, int> c;
  for (int f = 1; f < m.num_faces(); ++f) ++c[m.face_class(FaceHandle(f))];
  return c;
}

// Every edge with a wedge generator lies on that wedge's plane.
void expect_edges_on_wedge_planes(const Meshed& m) {
  const double tol = 1e-7 * m.scene.bounds().extent();
  long checked = 0;
  for (const ReceiverRecord& r : m.mesh.receivers()) {
    const ReceiverMesh& mesh = *r.mesh;
    for (int e = 0; e < mesh.num_edges(); ++e) {
      const HalfedgeHandle h = mesh.halfedge(EdgeHandle(e));
      for (const Generator& g : mesh.generators(EdgeHandle(e))) {
        if (g.type != SurfaceType::EmitterVertexEdge && g.type != SurfaceType::EmitterEdgeVertex) continue;
        const Wedge& w = m.mesh.wedges(g.emitter)[g.surface];
        for (VertexHandle v : {mesh.origin(h), mesh.target(h)}) {
          const Vec3 p = mesh.frame().to_3d(mesh.point(v));
          EXPECT_LE(std::abs(w.normal.dot(p) - w.offset), tol) << "receiver " << r.polygon << " edge " << e;
        }
        ++checked;
      }
    }
  }
  EXPECT_GT(checked, 0);
}

void expect_valid(const Meshed& m) {
  for (const ReceiverRecord& r : m.mesh.receivers())
    EXPECT_EQ(r.mesh->validate(), "") << m.scene.source << " receiver " << r.polygon;
}

// A square plate [0.3,0.7]^2 at z = 1 under the light [0,1]^2 at z = 2. From light vertex
// (xs, ys) the plate's edges project onto the floor at x' = 2x - xs (likewise y), so the 16 EV
// wedges through its edges and the 16 through its corners trace the lines x, y in
// {-0.4, 0.4, 0.6, 1.4}, each spanning [-0.4, 1.4] (the (edge, vertex) wedges fill the gaps
// between the (vertex, edge) ones along the same lines: coplanar wedges merge). Floor: a 3x3
// grid of cells (9 penumbra faces: every floor point under it sees the light partly, the
// centre sees a frame around the plate's shadow) plus the floor outside the square (1 light
// face with a hole) = 10 faces. The plate itself faces the light with nothing above: 1 light face.
TEST(Meshing, SquarePlateOverFloorHandCount) {
  SceneBuilder b = floor_and_light("square-plate");
  const ObjectId plate = b.add_object("plate", RGB::Constant(0.5), false);
  b.add_polygon(plate, quad_xy(0.3, 0.3, 0.7, 0.7, 1, true), "plate");
  const auto m = mesh_scene(b.build());
  const ReceiverRecord* floor = m->mesh.find(0, 0);
  ASSERT_NE(floor, nullptr);
  EXPECT_EQ(floor->mesh->num_faces() - 1, 10);
  EXPECT_EQ(floor->mesh->num_vertices(), 4 + 16);
  EXPECT_EQ(floor->mesh->num_edges(), 4 + 8 * 3);
  auto c = classes(*floor->mesh);
  EXPECT_EQ(c[FaceClass::Light], 1);
  EXPECT_EQ(c[FaceClass::Penumbra], 9);
  EXPECT_EQ(c[FaceClass::Umbra], 0);
  int groups = 0;
  for (int g : floor->penumbral_group) groups = std::max(groups, g + 1);
  EXPECT_EQ(groups, 1);
  const ReceiverRecord* top = m->mesh.find(1, 0);
  ASSERT_NE(top, nullptr);
  EXPECT_EQ(top->mesh->num_faces() - 1, 1);
  EXPECT_EQ(classes(*top->mesh)[FaceClass::Light], 1);
  expect_edges_on_wedge_planes(*m);
  expect_valid(*m);
}

// A box [-1,2]^2 x [0,1] standing on the floor, wider than the light [0,1]^2 at z = 2. The top
// edges project at x' = 2x - xs: x = -1 -> {-2, -3}, x = 2 -> {4, 3} (same in y), each line
// spanning [-3, 4]. The vertical edges are never silhouettes from the light (it lies inside the
// quadrant of each corner's two walls), and wedges through the bottom edges end on the floor at
// the box. The four bottom edges are D0 contact lines: the footprint [-1,2]^2. Floor faces: the
// 3x3 grid over [-3,4]^2 whose centre cell [-2,3]^2 holds the footprint — 4 corner + 4 side
// cells (penumbra), the centre ring (umbra: the box hides the whole light there), the footprint
// (umbra), and the floor outside (light) = 11. The box top: 1 light face; its walls and bottom
// face away from the light and receive nothing.
TEST(Meshing, BoxTouchingFloorHandCount) {
  SceneBuilder b = floor_and_light("box-on-floor");
  const ObjectId box = b.add_object("box", RGB::Constant(0.5), false);
  b.add_box(box, Vec3(-1, -1, 0), Vec3(2, 2, 1), "box");
  const auto m = mesh_scene(b.build());
  const ReceiverRecord* floor = m->mesh.find(0, 0);
  ASSERT_NE(floor, nullptr);
  EXPECT_EQ(floor->mesh->num_faces() - 1, 11);
  auto c = classes(*floor->mesh);
  EXPECT_EQ(c[FaceClass::Light], 1);
  EXPECT_EQ(c[FaceClass::Penumbra], 8);
  EXPECT_EQ(c[FaceClass::Umbra], 2);
  EXPECT_EQ(m->stats.d0_segments, 4);
  EXPECT_EQ(m->stats.receivers, 2);  // floor and box top
  expect_edges_on_wedge_planes(*m);
  expect_valid(*m);
}

// Can a polygon of this instance vanish at an event that involves two or more scene edges and
// at most one emitter feature — an E_eEE or EEE event (off in MeshingOptions' defaults) or a
// non-emitter EV event the mesh misses? That is the case when it has a scene-edge x scene-edge
// vertex (type 3), or when its boundary runs along two different scene edges (their projections
// can become concurrent with an emitter edge, or collinear: the plane of a blocker face cutting
// the emitter). A polygon bounded by one scene edge and emitter edges only vanishes at an
// emitter EV event.
bool may_vanish_at_later_event(const BackprojectionInstance& inst) {
  for (const BpPolygon& p : inst.polygons) {
    std::vector<int> scene_edges;
    auto visit = [&](const BpLoop& loop) {
      for (const BpVertex& v : loop.vertices) {
        if (v.element.type == BpElement::Type::SceneEdgeSceneEdge) scene_edges.insert(scene_edges.end(), {-1, -2});
        if (v.element.type == BpElement::Type::EmitterEdgeSceneEdge) scene_edges.push_back(v.element.b);
      }
    };
    visit(p.outer);
    for (const BpLoop& h : p.holes) visit(h);
    std::sort(scene_edges.begin(), scene_edges.end());
    if (std::unique(scene_edges.begin(), scene_edges.end()) - scene_edges.begin() >= 2) return true;
  }
  return false;
}

struct Disagreements {
  long checked = 0;
  long light = 0;      // light vs not light that emitter EV events decide
  long umbra = 0;      // umbra vs penumbra that emitter EV events decide
  long umbra_eee = 0;  // umbra vs penumbra at a later event type (may_vanish_at_later_event)
  long light_eee = 0;  // light vs penumbra at a later event type
};

// Random points strictly inside every face (never its interior point, where an explicit face's
// lists were computed), classified by the exact explicit backprojection: light faces see the
// whole emitter, umbra faces none of it, penumbra faces part of it.
Disagreements classification_disagreements(const Meshed& m, int per_face) {
  const ExplicitBackprojector bp(m.scene, *m.tracer);
  const BackprojectionEvaluator eval(m.scene);
  Pcg32 rng(99, 1);
  Disagreements d;
  for (const ReceiverRecord& r : m.mesh.receivers()) {
    const ReceiverMesh& mesh = *r.mesh;
    const Emitter& em = m.scene.emitters[r.emitter];
    for (int fi = 1; fi < mesh.num_faces(); ++fi) {
      const FaceHandle f(fi);
      std::vector<Vec2> pts;
      Box2 box;
      for (const auto& loop : mesh.boundary_polylines(f, 8))
        for (const Vec2& q : loop) box.extend(q);
      for (int tries = 0; tries < 200 && int(pts.size()) < per_face; ++tries) {
        const Vec2 q(box.lo.x() + rng.uniform() * (box.hi.x() - box.lo.x()),
                     box.lo.y() + rng.uniform() * (box.hi.y() - box.lo.y()));
        const LocateResult lr = mesh.locate(q);
        if (lr.kind == LocateResult::Kind::Face && lr.face == f) pts.push_back(q);
      }
      const BackprojectionInstance at_face = bp.compute(r.emitter, mesh.frame().to_3d(mesh.interior_point(f)));
      for (const Vec2& q : pts) {
        const BackprojectionInstance inst = bp.compute(r.emitter, mesh.frame().to_3d(q));
        const FaceClass truth =
            inst.empty() ? FaceClass::Umbra : (inst.full(em) ? FaceClass::Light : FaceClass::Penumbra);
        const FaceClass cls = mesh.face_class(f);
        ++d.checked;
        if (truth == cls) continue;
        const bool light_wrong = truth == FaceClass::Light || cls == FaceClass::Light;
        // The classes are read from the incremental backprojections: where the mesh lacks a
        // later event type, a face's lists (and so its class) can miss, or keep, a shadow piece
        // that such an event bounds, light or not.
        const FaceBackprojection* stored = m.bps.of(mesh, f);
        const bool blamed = may_vanish_at_later_event(inst) || may_vanish_at_later_event(at_face) ||
                            (stored && may_vanish_at_later_event(eval.instance(*stored, mesh.frame().to_3d(q))));
        (blamed ? (light_wrong ? d.light_eee : d.umbra_eee) : (light_wrong ? d.light : d.umbra))++;
        if (!blamed && d.light + d.umbra <= 5)
          ADD_FAILURE() << m.scene.source << ": receiver " << r.polygon << " face " << fi << " classified " << int(cls)
                        << " but the point " << mesh.frame().to_3d(q).transpose() << " is " << int(truth) << " ("
                        << inst.signature() << "; at the face's interior point " << at_face.signature() << ")";
      }
    }
  }
  return d;
}

TEST(Meshing, ClassificationAgreesWithExplicitOnHandScenes) {
  for (int which = 0; which < 3; ++which) {
    SceneBuilder b = floor_and_light("hand-" + std::to_string(which));
    const ObjectId o = b.add_object("blocker", RGB::Constant(0.5), false);
    if (which == 0) b.add_polygon(o, quad_xy(0.3, 0.3, 0.7, 0.7, 1, true), "plate");
    if (which == 1) b.add_box(o, Vec3(-1, -1, 0), Vec3(2, 2, 1), "box");
    if (which == 2) {  // two overlapping blockers at different heights
      b.add_polygon(o, quad_xy(0.1, 0.2, 0.6, 0.7, 1.2, true), "upper");
      const ObjectId o2 = b.add_object("lower", RGB::Constant(0.5), false);
      b.add_box(o2, Vec3(0.35, 0.05, 0.5), Vec3(0.9, 0.5, 0.7), "lower");
    }
    const auto m = mesh_scene(b.build());
    const Disagreements d = classification_disagreements(*m, 4);
    EXPECT_EQ(d.light + d.umbra + d.umbra_eee + d.light_eee, 0);
    EXPECT_GT(d.checked, 10);
    expect_edges_on_wedge_planes(*m);
    expect_valid(*m);
  }
}

class BuiltinMeshing : public ::testing::TestWithParam<std::string> {};

TEST_P(BuiltinMeshing, ValidClassifiedAndOnWedgePlanes) {
  const auto m = mesh_scene(make_builtin_scene(GetParam()));
  expect_valid(*m);
  expect_edges_on_wedge_planes(*m);
  // The classes are exact where the face's lists are, i.e. except where the mesh lacks an
  // E_eEE, EEE or non-emitter EV event that bounds a piece of the visible region (not computed
  // yet): those are counted and reported, never hidden.
  const Disagreements d = classification_disagreements(*m, 2);
  EXPECT_EQ(d.light, 0);
  EXPECT_EQ(d.umbra, 0);
  if (GetParam() == "simple") {
    EXPECT_EQ(d.umbra_eee + d.light_eee, 0);  // all its events are emitter EV
  }
  EXPECT_GT(m->bp_stats.faces_penumbra, 0);
  std::printf(
      "%s: n=%ld s=%ld light=%ld penumbra=%ld umbra=%ld; %ld points checked, %ld umbra/penumbra and %ld "
      "light/penumbra disagreements due to later event types; %.3f s\n",
      GetParam().c_str(), m->stats.n, m->stats.s, m->bp_stats.faces_light, m->bp_stats.faces_penumbra,
      m->bp_stats.faces_umbra, d.checked, d.umbra_eee, d.light_eee, m->stats.time_s);
}

TEST_P(BuiltinMeshing, GridAndNoGridGiveIdenticalMeshes) {
  const auto a = mesh_scene(make_builtin_scene(GetParam()), true);
  const auto b = mesh_scene(make_builtin_scene(GetParam()), false);
  ASSERT_EQ(a->mesh.receivers().size(), b->mesh.receivers().size());
  EXPECT_EQ(a->stats.s, b->stats.s);
  for (size_t i = 0; i < a->mesh.receivers().size(); ++i) {
    const ReceiverMesh& ma = *a->mesh.receivers()[i].mesh;
    const ReceiverMesh& mb = *b->mesh.receivers()[i].mesh;
    ASSERT_EQ(ma.num_vertices(), mb.num_vertices());
    ASSERT_EQ(ma.num_edges(), mb.num_edges());
    ASSERT_EQ(ma.num_faces(), mb.num_faces());
    for (int e = 0; e < ma.num_edges(); ++e) {
      const HalfedgeHandle ha = ma.halfedge(EdgeHandle(e)), hb = mb.halfedge(EdgeHandle(e));
      EXPECT_EQ(ma.point(ma.origin(ha)), mb.point(mb.origin(hb)));
      EXPECT_EQ(ma.point(ma.target(ha)), mb.point(mb.target(hb)));
      EXPECT_EQ(ma.generators(EdgeHandle(e)), mb.generators(EdgeHandle(e)));
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Builtins, BuiltinMeshing,
                         ::testing::Values("simple", "table", "desk", "desk-chair", "2desks", "2desks-2chairs",
                                           "cornell", "office-1"),
                         [](const auto& i) {
                           std::string s = i.param;
                           for (char& ch : s)
                             if (!std::isalnum(static_cast<unsigned char>(ch))) ch = '_';
                           return s;
                         });

}  // namespace
}  // namespace penumbra

// Receiver mesh (§3.1): construction, simple insertions, the lonely -> dangly -> closed life
// cycle of a chain with hole reassignment, point location, areas and interior points.
#include <gtest/gtest.h>

#include <cmath>
#include <thread>

#include "mesh/receiver_mesh.h"

using namespace penumbra;

namespace {
std::vector<Vec2> unit_square() { return {Vec2(0, 0), Vec2(1, 0), Vec2(1, 1), Vec2(0, 1)}; }
Generator gen(int surface, SurfaceType t = SurfaceType::EmitterVertexEdge) {
  Generator g;
  g.type = t;
  g.emitter = 0;
  g.surface = surface;
  g.ids = {surface, surface + 1, -1};
  return g;
}
ReceiverMesh::Options checked() {
  ReceiverMesh::Options o;
  o.validate_each_insert = true;
  return o;
}
int bounded_faces(const ReceiverMesh& m) { return m.num_faces() - 1; }
}  // namespace

TEST(MeshBasic, OutlineOnly) {
  ReceiverMesh m(unit_square(), checked());
  EXPECT_EQ(m.validate(), "");
  EXPECT_EQ(m.num_vertices(), 4);
  EXPECT_EQ(m.num_edges(), 4);
  EXPECT_EQ(m.num_faces(), 2);
  EXPECT_NEAR(m.area(FaceHandle(1)), 1.0, 1e-15);
  const Vec2 p = m.interior_point(FaceHandle(1));
  EXPECT_EQ(m.locate(p).face, FaceHandle(1));
  EXPECT_EQ(m.locate(Vec2(2, 2)).face, m.unbounded_face());
  EXPECT_EQ(m.locate(Vec2(0.5, 0)).kind, LocateResult::Kind::Edge);
  EXPECT_EQ(m.locate(Vec2(1, 1)).kind, LocateResult::Kind::Vertex);
}

TEST(MeshBasic, ClockwiseOutlineIsReoriented) {
  std::vector<Vec2> o = unit_square();
  std::reverse(o.begin(), o.end());
  ReceiverMesh m(o, checked());
  EXPECT_EQ(m.validate(), "");
  EXPECT_NEAR(m.area(FaceHandle(1)), 1.0, 1e-15);
}

TEST(MeshBasic, SegmentAcrossSplitsFace) {
  ReceiverMesh m(unit_square(), checked());
  auto r = m.insert(Curve::segment(Vec2(-0.5, 0.25), Vec2(1.5, 0.75)), gen(10));
  EXPECT_EQ(m.validate(), "");
  EXPECT_EQ(r.faces_crossed, 1);
  EXPECT_EQ(m.num_vertices(), 6);
  EXPECT_EQ(m.num_edges(), 7);
  EXPECT_EQ(bounded_faces(m), 2);
  EXPECT_NEAR(m.area(FaceHandle(1)) + m.area(FaceHandle(2)), 1.0, 1e-14);
  EXPECT_NEAR(m.area(FaceHandle(1)), 0.5, 1e-14);
  EXPECT_EQ(m.stats().clipped_pieces, 2);
}

TEST(MeshBasic, OverlapWithBoundaryMergesGenerators) {
  ReceiverMesh m(unit_square(), checked());
  m.insert(Curve::segment(Vec2(0.25, 0), Vec2(0.75, 0)), gen(3));
  EXPECT_EQ(m.validate(), "");
  EXPECT_EQ(m.num_vertices(), 6);
  EXPECT_EQ(m.num_edges(), 6);
  EXPECT_EQ(bounded_faces(m), 1);
  int merged = 0;
  for (int e = 0; e < m.num_edges(); ++e)
    if (m.generators(EdgeHandle(e)).size() == 2) {
      ++merged;
      EXPECT_EQ(m.generators(EdgeHandle(e))[0].type, SurfaceType::EmitterVertexEdge);
      EXPECT_EQ(m.generators(EdgeHandle(e))[1].type, SurfaceType::PolygonBoundary);
    }
  EXPECT_EQ(merged, 1);
}

// A shadow outline drawn edge by edge: lonely, then dangly, then closed (a face splits off), with
// a lonely edge and a closed hole inside that must move to the new face.
TEST(MeshBasic, LonelyDanglyClosedLifeCycle) {
  ReceiverMesh m(unit_square(), checked());
  // An inner lonely edge and a small closed triangle, both inside the future square chain.
  m.insert(Curve::segment(Vec2(0.4, 0.45), Vec2(0.5, 0.5)), gen(100));
  EXPECT_EQ(m.edge_kind(EdgeHandle(4)), EdgeKind::Lonely);
  {
    InsertHint h;
    const Vec2 t[3] = {Vec2(0.55, 0.35), Vec2(0.65, 0.35), Vec2(0.6, 0.42)};
    for (int i = 0; i < 3; ++i) h = m.insert(Curve::segment(t[i], t[(i + 1) % 3]), gen(200 + i), h).hint;
  }
  EXPECT_EQ(bounded_faces(m), 2);
  // The chain: 4 edges of a square around both.
  const Vec2 q[4] = {Vec2(0.2, 0.2), Vec2(0.8, 0.2), Vec2(0.8, 0.8), Vec2(0.2, 0.8)};
  InsertHint h;
  const long hits0 = m.stats().hint_vertex_hits;
  auto r0 = m.insert(Curve::segment(q[0], q[1]), gen(1), h);
  EXPECT_EQ(m.edge_kind(m.edge(r0.pieces[0])), EdgeKind::Lonely);
  EXPECT_EQ(m.face(r0.pieces[0]), m.face(m.twin(r0.pieces[0])));
  auto r1 = m.insert(Curve::segment(q[1], q[2]), gen(2), r0.hint);
  EXPECT_EQ(m.edge_kind(m.edge(r1.pieces[0])), EdgeKind::Lonely);  // still a chain touching no boundary
  EXPECT_EQ(m.stats().hint_vertex_hits - hits0, 1);
  // Attach the chain to the receiver boundary: now it is dangly.
  auto rb = m.insert(Curve::segment(q[2], Vec2(1.0, 0.8)), gen(9));
  EXPECT_EQ(m.edge_kind(m.edge(r1.pieces[0])), EdgeKind::Dangly);
  EXPECT_EQ(m.edge_kind(m.edge(rb.pieces[0])), EdgeKind::Dangly);
  auto r2 = m.insert(Curve::segment(q[2], q[3]), gen(3), rb.hint);
  EXPECT_EQ(bounded_faces(m), 2);
  auto r3 = m.insert(Curve::segment(q[3], q[0]), gen(4), r2.hint);
  EXPECT_EQ(m.validate(), "");
  EXPECT_EQ(bounded_faces(m), 3);  // receiver minus square, square minus triangle, triangle
  const FaceHandle inner = m.face(r3.pieces[0]);
  const FaceHandle outer = m.face(m.twin(r3.pieces[0]));
  EXPECT_NE(inner, outer);
  EXPECT_NEAR(m.area(inner), 0.36 - 0.5 * 0.1 * 0.07, 1e-14);
  EXPECT_NEAR(m.area(outer), 1 - 0.36, 1e-14);
  // Both holes moved to the square's face.
  EXPECT_EQ(m.holes(inner).size(), 2u);
  EXPECT_EQ(m.holes(outer).size(), 0u);
  EXPECT_EQ(m.face(HalfedgeHandle(8)), inner);  // the lonely edge
  EXPECT_EQ(m.locate(Vec2(0.3, 0.6)).face, inner);
  EXPECT_EQ(m.locate(Vec2(0.1, 0.1)).face, outer);
  EXPECT_EQ(m.locate(Vec2(0.6, 0.37)).face, m.locate(Vec2(0.6, 0.38)).face);
  for (int f = 1; f < m.num_faces(); ++f) EXPECT_EQ(m.locate(m.interior_point(FaceHandle(f))).face, FaceHandle(f));
}

// Closing a chain whose component is a hole: the enclosed side becomes the new face.
TEST(MeshBasic, ClosingALonelyChainInsideAFace) {
  ReceiverMesh m(unit_square(), checked());
  const Vec2 p[5] = {Vec2(0.3, 0.3), Vec2(0.7, 0.3), Vec2(0.7, 0.7), Vec2(0.5, 0.9), Vec2(0.3, 0.7)};
  InsertHint h;
  for (int i = 0; i < 5; ++i) h = m.insert(Curve::segment(p[i], p[(i + 1) % 5]), gen(i), h).hint;
  EXPECT_EQ(m.validate(), "");
  EXPECT_EQ(bounded_faces(m), 2);
  const FaceHandle in = m.locate(Vec2(0.5, 0.5)).face;
  EXPECT_NEAR(m.area(in), 0.16 + 0.5 * 0.4 * 0.2, 1e-14);
  EXPECT_NEAR(m.area(FaceHandle(1)), 1 - m.area(in), 1e-14);
  EXPECT_EQ(m.stats().hint_vertex_hits, 4);
  // Vertex tags: the chain's corners carry the surfaces of both edges meeting there.
  const LocateResult v = m.locate(p[1]);
  ASSERT_EQ(v.kind, LocateResult::Kind::Vertex);
  EXPECT_EQ(m.tags(v.vertex), (std::vector<int>{0, 1}));
}

TEST(MeshBasic, CrossingChainsAndRepeatedSegments) {
  ReceiverMesh m(unit_square(), checked());
  const Generator g = gen(1);
  m.insert(Curve::segment(Vec2(0.1, 0.5), Vec2(0.9, 0.5)), g);
  m.insert(Curve::segment(Vec2(0.5, 0.1), Vec2(0.5, 0.9)), gen(2));
  m.insert(Curve::segment(Vec2(0.9, 0.5), Vec2(0.1, 0.5)), gen(3));  // repeated, reversed
  m.insert(Curve::segment(Vec2(0.2, 0.2), Vec2(0.8, 0.8)), gen(4));  // through the crossing vertex
  EXPECT_EQ(m.validate(), "");
  EXPECT_EQ(m.num_vertices(), 4 + 7);
  EXPECT_EQ(bounded_faces(m), 1);
  for (int e = 4; e < m.num_edges(); ++e) EXPECT_GE(m.generators(EdgeHandle(e)).size(), 1u);
}

TEST(MeshBasic, NonConvexReceiverClipsIntoPieces) {
  // A U-shaped receiver: a horizontal segment through both arms gives two pieces.
  std::vector<Vec2> u{Vec2(0, 0), Vec2(3, 0), Vec2(3, 3), Vec2(2, 3), Vec2(2, 1), Vec2(1, 1), Vec2(1, 3), Vec2(0, 3)};
  ReceiverMesh m(u, checked());
  auto r = m.insert(Curve::segment(Vec2(-1, 2), Vec2(4, 2)), gen(1));
  EXPECT_EQ(m.validate(), "");
  EXPECT_EQ(r.faces_crossed, 2);
  EXPECT_EQ(bounded_faces(m), 3);
  double total = 0;
  for (int f = 1; f < m.num_faces(); ++f) total += m.area(FaceHandle(f));
  EXPECT_NEAR(total, 7.0, 1e-13);
}

TEST(MeshBasic, FrameRoundTrip) {
  const std::vector<Vec3> poly{Vec3(0, 0, 1), Vec3(2, 0, 1), Vec3(2, 0, 3), Vec3(0, 0, 3)};
  const ReceiverFrame f = ReceiverFrame::for_polygon(poly, Vec3(0, -1, 0));
  for (const Vec3& p : poly) EXPECT_NEAR((f.to_3d(f.to_2d(p)) - p).norm(), 0, 1e-15);
  ReceiverMesh m(f, poly, checked());
  EXPECT_NEAR(m.area(FaceHandle(1)), 4.0, 1e-14);
  EXPECT_NEAR(f.u.cross(f.v).dot(f.normal), 1.0, 1e-15);
}

// §3.3.1: a curve ending "at the vertex with the same tags" joins that vertex even when its own
// construction of the end point is off by more than the snap distance.
TEST(MeshBasic, JoinVertexBySameGenerators) {
  ReceiverMesh m(unit_square(), checked());
  m.insert(Curve::segment(Vec2(0.1, 0.1), Vec2(0.9, 0.9)), gen(1));
  m.insert(Curve::segment(Vec2(0.1, 0.9), Vec2(0.9, 0.1)), gen(2));
  const VertexHandle v = m.find_vertex_with_tags({1, 2}, Vec2(0.5, 0.5), 1e-3);
  ASSERT_TRUE(v.valid());
  EXPECT_EQ(m.tags(v), (std::vector<int>{1, 2}));
  const int nv = m.num_vertices();
  const Vec2 off = m.point(v) + Vec2(3e-7, -2e-7);  // 1e-9 snapping would miss it
  InsertHint h;
  h.join_source = v;
  const auto r = m.insert(Curve::segment(off, Vec2(0.5, 0.95)), gen(3, SurfaceType::EeEE), h);
  EXPECT_EQ(m.validate(), "");
  ASSERT_EQ(r.pieces.size(), 1u);
  EXPECT_EQ(m.origin(r.pieces[0]), v);
  EXPECT_EQ(m.num_vertices(), nv + 1);
  EXPECT_EQ(m.tags(v), (std::vector<int>{1, 2, 3}));
  EXPECT_FALSE(m.find_vertex_with_tags({1, 7}, Vec2(0.5, 0.5), 1e-3).valid());
  h.join_source = v;
  EXPECT_THROW(m.insert(Curve::segment(Vec2(0.2, 0.5), Vec2(0.3, 0.6)), gen(4), h), std::invalid_argument);
  EXPECT_EQ(m.bounded_faces().size(), size_t(m.num_faces() - 1));
}

// Point location only reads the mesh: threads that each own a LocateScratch query one const mesh
// at once (the mesh renderer does, without a lock) and get exactly the serial answers. The
// oracle is the same queries run one after another with a single scratch.
TEST(MeshBasic, ConcurrentLocateWithOwnScratchMatchesSerial) {
  ReceiverMesh m(unit_square(), checked());
  for (int i = 0; i < 24; ++i) {  // a fan of chords and a grid of short segments: many faces
    const double a = 0.13 * i;
    m.insert(Curve::segment(Vec2(0.5 + 0.7 * std::cos(a), 0.5 + 0.7 * std::sin(a)),
                            Vec2(0.5 - 0.7 * std::cos(a + 0.4), 0.5 - 0.7 * std::sin(a + 0.4))),
             gen(i));
  }
  ASSERT_EQ(m.validate(), "");
  ASSERT_GT(m.num_faces(), 100);
  std::vector<Vec2> q;
  for (int i = 0; i < 4000; ++i) q.push_back(Vec2(std::fmod(0.618034 * i, 1.0), std::fmod(0.414214 * i + 0.1, 1.0)));
  auto run = [&](const ReceiverMesh& mesh, size_t begin, size_t step, std::vector<LocateResult>& out) {
    LocateScratch scratch;
    FaceHandle hint;
    for (size_t i = begin; i < q.size(); i += step) {
      out[i] = mesh.locate(q[i], hint, scratch);
      if (out[i].kind == LocateResult::Kind::Face) hint = out[i].face;
    }
  };
  const ReceiverMesh& cm = m;
  std::vector<LocateResult> serial(q.size()), parallel(q.size());
  run(cm, 0, 1, serial);
  std::vector<std::thread> threads;
  for (size_t t = 0; t < 4; ++t) threads.emplace_back([&, t] { run(cm, t, 4, parallel); });
  for (std::thread& t : threads) t.join();
  int faces = 0;
  for (size_t i = 0; i < q.size(); ++i) {
    ASSERT_EQ(int(parallel[i].kind), int(serial[i].kind)) << i;
    EXPECT_EQ(parallel[i].face, serial[i].face) << i;
    EXPECT_EQ(parallel[i].halfedge, serial[i].halfedge) << i;
    EXPECT_EQ(parallel[i].vertex, serial[i].vertex) << i;
    faces += serial[i].kind == LocateResult::Kind::Face;
  }
  EXPECT_GT(faces, 3900);
}

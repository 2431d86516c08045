// Face classification (backprojection/classify.h) against the exact explicit backprojection at
// random points of every face: a light face sees the whole emitter everywhere, an umbra face
// none of it, a penumbra face part of it. The points are drawn uniformly in the face's bounding
// box and kept when the exact point-in-polygon test on the face's boundary (geometry/predicates)
// and point location both put them strictly inside — never the face's interior point, from
// which the lists (and so the class) of an explicit face were computed. On meshes with every
// event type of these scenes (D0, emitter and non-emitter EV, E_eEE, EEE) the classes must agree
// at every point, with the incremental lists and with the explicit ones.
#include <gtest/gtest.h>

#include <filesystem>

#include "accel/ray_tracer.h"
#include "backprojection/classify.h"
#include "backprojection/explicit.h"
#include "geometry/predicates.h"
#include "io/scene_loader.h"
#include "scene/builder.h"
#include "scene/builtin.h"
#include "scene_fixtures.h"
#include "test_paths.h"
#include "util/random.h"

namespace penumbra {
namespace {

struct Tally {
  long faces = 0, sampled_faces = 0, points = 0, wrong = 0;
};

void check_classes(const Scene& scene, BpMethod method, int per_face, Tally& t) {
  const RayTracer tracer(scene);
  MeshingOptions o;
  o.eeee = o.eee = true;
  DiscontinuityMesh dm = build_discontinuity_mesh(scene, o, nullptr);
  const MeshBackprojections bps = compute_backprojections(dm, tracer, method, 0, nullptr);
  const ExplicitBackprojector bp(scene, tracer);
  Pcg32 rng(17, 3);
  for (const ReceiverRecord& r : dm.receivers()) {
    const ReceiverMesh& mesh = *r.mesh;
    const Emitter& em = scene.emitters[r.emitter];
    for (int fi = 1; fi < mesh.num_faces(); ++fi) {
      const FaceHandle f(fi);
      ++t.faces;
      const auto loops = mesh.boundary_polylines(f, 64);
      Box2 box;
      for (const auto& loop : loops)
        for (const Vec2& q : loop) box.extend(q);
      int got = 0;
      for (int tries = 0; tries < 400 && got < per_face; ++tries) {
        const Vec2 q(box.lo.x() + rng.uniform() * (box.hi.x() - box.lo.x()),
                     box.lo.y() + rng.uniform() * (box.hi.y() - box.lo.y()));
        if (point_in_loops(loops, q) != PolygonSide::Inside) continue;
        const LocateResult lr = mesh.locate(q);
        if (lr.kind != LocateResult::Kind::Face || lr.face != f) continue;
        ++got;
        const BackprojectionInstance inst = bp.compute(r.emitter, mesh.frame().to_3d(q));
        const FaceClass truth =
            inst.empty() ? FaceClass::Umbra : (inst.full(em) ? FaceClass::Light : FaceClass::Penumbra);
        ++t.points;
        if (truth != mesh.face_class(f) && ++t.wrong <= 5)
          ADD_FAILURE() << scene.source << " (" << to_string(method) << "): receiver " << r.polygon << " face " << fi
                        << " is " << face_class_name(mesh.face_class(f)) << " but the point "
                        << mesh.frame().to_3d(q).transpose() << " is " << face_class_name(truth) << " ("
                        << inst.signature() << ")";
      }
      t.sampled_faces += got > 0;
    }
  }
}

void expect_sampled(const Tally& t, const std::string& what) {
  EXPECT_EQ(t.wrong, 0) << what;
  EXPECT_GT(t.points, 2 * t.faces) << what;
  // Faces too thin to hit in 400 draws from their box are few (slivers along coincident events).
  EXPECT_GE(t.sampled_faces, t.faces * 95 / 100) << what;
  std::printf("%s: %ld faces (%ld sampled), %ld random points, %ld misclassified\n", what.c_str(), t.faces,
              t.sampled_faces, t.points, t.wrong);
}

Scene overlapping_blockers_scene() {
  SceneBuilder b("test:overlapping-blockers");
  const ObjectId floor = b.add_object("floor", RGB::Constant(0.8), false);
  b.add_polygon(floor, testing::rect_z(-6, 7, -6, 7, 0, false), "floor");
  const ObjectId o = b.add_object("upper", RGB::Constant(0.5), false);
  b.add_polygon(o, testing::rect_z(0.1, 0.6, 0.2, 0.7, 1.2, false), "upper");
  const ObjectId o2 = b.add_object("lower", RGB::Constant(0.5), false);
  b.add_box(o2, Vec3(0.35, 0.05, 0.5), Vec3(0.9, 0.5, 0.7), "lower");
  b.add_emitter("light", testing::rect_z(0, 1, 0, 1, 2, true), RGB::Constant(10), "light");
  return b.build();
}

TEST(Classification, RandomPointsOfEveryFaceOnHandScenes) {
  for (BpMethod method : {BpMethod::Incremental, BpMethod::Explicit}) {
    Tally t;
    check_classes(testing::box_on_floor_scene(), method, 4, t);
    check_classes(overlapping_blockers_scene(), method, 4, t);
    check_classes(make_builtin_scene("simple"), method, 4, t);
    expect_sampled(t, std::string("hand scenes, ") + to_string(method));
  }
}

TEST(Classification, RandomPointsOfEveryFaceOnTable) {
  Tally t;
  check_classes(make_builtin_scene("table"), BpMethod::Incremental, 3, t);
  expect_sampled(t, "builtin:table");
}

TEST(Classification, RandomPointsOfEveryFaceOnSharedModels) {
  if (!std::filesystem::exists(testing::shared_dir() + "/scenes/peer-models")) GTEST_SKIP() << "needs ../shared/scenes";
  Tally t;
  for (const char* m : {"cube", "four-boxes", "eee-test"})
    check_classes(load_scene(testing::shared_dir() + "/scenes/peer-models/" + m + ".obj"), BpMethod::Incremental, 3, t);
  expect_sampled(t, "peer models");
}

}  // namespace
}  // namespace penumbra

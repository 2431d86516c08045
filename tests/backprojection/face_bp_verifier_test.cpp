// The completeness verifier (paper §4.1): 100% complete faces on all-emitter-EV scenes, and it
// fails a planted error (one face's lists corrupted) — the verifier must be able to fail.
#include <gtest/gtest.h>

#include "backprojection/classify.h"
#include "backprojection/verifier.h"
#include "face_bp_support.h"

namespace penumbra {
namespace {

using testing::mesh_it;

VerifyReport verify(const testing::MeshedScene& m, MeshBackprojections& bps, int k) {
  VerifyOptions o;
  o.points_per_face = k;
  o.threads = 1;
  return verify_backprojections(m.dm, bps, *m.tracer, o);
}

TEST(Verifier, AllFacesCompleteOnEmitterEvScenes) {
  for (Scene s : {make_builtin_scene("simple"), testing::tilted_plate_scene(), testing::floating_box_scene()}) {
    const auto m = mesh_it(std::move(s));
    BackprojectionStats st;
    MeshBackprojections bps = compute_backprojections(m->dm, *m->tracer, BpMethod::Incremental, 1, &st);
    const VerifyReport r = verify(*m, bps, 3);
    EXPECT_EQ(r.faces_complete, r.faces_checked) << m->scene.source << ": " << r.to_json().dump();
    EXPECT_LE(r.worst_relative_error, 1e-6) << m->scene.source;
    EXPECT_TRUE(r.pass());
    EXPECT_GT(r.points, 2 * r.faces_checked);
  }
}

TEST(Verifier, FindsAPlantedError) {
  const auto m = mesh_it(make_builtin_scene("simple"));
  BackprojectionStats st;
  MeshBackprojections bps = compute_backprojections(m->dm, *m->tracer, BpMethod::Incremental, 1, &st);
  // Corrupt the lists of one penumbral face: drop its first loop's last element (a vertex of
  // the visible region missing) — a new store entry so only this face is affected.
  const ReceiverRecord* target = nullptr;
  FaceHandle face;
  for (const ReceiverRecord& r : m->dm.receivers())
    for (int f = 1; f < r.mesh->num_faces() && !target; ++f) {
      const FaceBackprojection* b = bps.of(*r.mesh, FaceHandle(f));
      if (r.mesh->face_class(FaceHandle(f)) == FaceClass::Penumbra && b && b->loop_end[0] > 3)
        target = &r, face = FaceHandle(f);
    }
  ASSERT_NE(target, nullptr);
  FaceBackprojection bad = *bps.of(*target->mesh, face);
  bad.elements.erase(bad.elements.begin() + bad.loop_end[0] - 1);
  for (int& e : bad.loop_end) --e;
  target->mesh->set_backprojection(face, bps.store.intern(bad));
  const VerifyReport r = verify(*m, bps, 2);
  EXPECT_FALSE(r.pass());
  ASSERT_EQ(r.incomplete.size(), 1u);
  EXPECT_EQ(r.incomplete[0].face, face.i);
  EXPECT_EQ(r.incomplete[0].polygon, target->polygon);
  EXPECT_GT(r.worst_relative_error, 1e-6);
}

}  // namespace
}  // namespace penumbra

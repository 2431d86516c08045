#include "backprojection/classify.h"

#include <chrono>

namespace penumbra {

void classify_faces(DiscontinuityMesh& dm, const MeshBackprojections& bps, ClassificationStats* stats) {
  ClassificationStats st;
  const Scene& scene = dm.scene();
  std::vector<FaceBackprojection> full(scene.emitters.size());
  for (EmitterId k = 0; k < EmitterId(scene.emitters.size()); ++k) full[k] = full_lists(k, scene.emitters[k]);
  for (ReceiverRecord& rec : dm.receivers()) {
    ReceiverMesh& m = *rec.mesh;
    for (int fi = 1; fi < m.num_faces(); ++fi) {
      const FaceHandle f(fi);
      const FaceBackprojection* bp = bps.of(m, f);
      FaceClass cls = FaceClass::Unknown;
      if (bp)
        cls = bp->empty() ? FaceClass::Umbra : (*bp == full[rec.emitter] ? FaceClass::Light : FaceClass::Penumbra);
      m.set_face_class(f, cls);
      st.light += cls == FaceClass::Light;
      st.penumbra += cls == FaceClass::Penumbra;
      st.umbra += cls == FaceClass::Umbra;
    }
    // Penumbral groups: connected penumbra faces across event edges.
    rec.penumbral_group.assign(m.num_faces(), -1);
    int groups = 0;
    for (int fi = 1; fi < m.num_faces(); ++fi) {
      if (m.face_class(FaceHandle(fi)) != FaceClass::Penumbra || rec.penumbral_group[fi] >= 0) continue;
      std::vector<int> stack{fi};
      rec.penumbral_group[fi] = groups;
      while (!stack.empty()) {
        const int g = stack.back();
        stack.pop_back();
        for (HalfedgeHandle h : m.boundary_halfedges(FaceHandle(g))) {
          const int nb = m.neighbour(h).i;
          if (nb <= 0 || rec.penumbral_group[nb] >= 0 || m.face_class(FaceHandle(nb)) != FaceClass::Penumbra) continue;
          rec.penumbral_group[nb] = groups;
          stack.push_back(nb);
        }
      }
      ++groups;
    }
    st.penumbral_groups += groups;
  }
  if (stats) *stats = st;
}

MeshBackprojections compute_backprojections(DiscontinuityMesh& dm, const RayTracer& tracer, BpMethod method,
                                            int threads, BackprojectionStats* stats) {
  const auto t0 = std::chrono::steady_clock::now();
  BackprojectionStats st;
  MeshBackprojections out = backproject_faces(dm, tracer, method, threads, &st);
  if (method != BpMethod::None) {
    const auto t_classify = std::chrono::steady_clock::now();
    ClassificationStats cs;
    classify_faces(dm, out, &cs);
    st.faces_light = cs.light, st.faces_penumbra = cs.penumbra, st.faces_umbra = cs.umbra;
    st.penumbral_groups = cs.penumbral_groups;
    st.time_classify_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t_classify).count();
    st.time_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }
  if (stats) *stats = st;
  return out;
}

}  // namespace penumbra

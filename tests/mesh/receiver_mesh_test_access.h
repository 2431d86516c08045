// Meshes corrupted on purpose, for testing validate() and validate_changes(): each corruption is
// what a defect in one of insert()'s primitives would leave, applied to what the last insertion
// changed (the elements validate_changes() is given), through the same primitives where there
// is one. Returns false when the mesh offers no place for that corruption.
#pragma once
#include <algorithm>
#include <utility>
#include <vector>

#include "geometry/predicates.h"
#include "mesh/receiver_mesh.h"

namespace penumbra {

struct ReceiverMeshTestAccess {
  enum class Corruption {
    UnsplitCrossing,  // an edge linked in across another edge (events missed a crossing)
    DuplicateEdge,    // a second edge on a new edge's curve (place() missed the overlap)
    BentSplit,        // a new edge split at a point well off it (a wrong split point)
    MisplacedHole,    // a hole moved to the wrong face (hole reassignment after a face split)
    BadGenerators,    // a new edge's generator list with a duplicate (merge_generators)
    UnsortedTags,     // a new vertex's tags out of order (add_tag)
    WrongRotation,    // a new edge linked into the wrong sector at its source (find_pred)
  };
  static constexpr Corruption kAll[] = {
      Corruption::UnsplitCrossing, Corruption::DuplicateEdge, Corruption::BentSplit,    Corruption::MisplacedHole,
      Corruption::BadGenerators,   Corruption::UnsortedTags,  Corruption::WrongRotation};

  // insert_edge(u, v, c) where insert_edge would not throw (both ends' sectors in one face).
  static bool link_edge(ReceiverMesh& m, int u, int v, const Curve& c, const GeneratorList& g) {
    const int x = m.find_pred(u, m.dir_key(c)), x2 = m.find_pred(v, m.dir_key(c.reversed()));
    if (m.ccbs_[m.hes_[x].ccb].face != m.ccbs_[m.hes_[x2].ccb].face) return false;
    m.insert_edge(u, v, c, g, -1);
    return true;
  }

  static bool corrupt(ReceiverMesh& m, Corruption k) {
    const int E = m.num_edges(), V = m.num_vertices();
    const int e_new = m.checked_edges_ < E ? E - 1 : -1;  // the last new edge, if any
    switch (k) {
      case Corruption::UnsplitCrossing: {
        // Two vertices on the boundary of one face whose segment crosses an edge away from its
        // ends (a dangly edge, or the boundary of a non-convex face), linked directly. Faces on
        // the sides of new edges first, then every face.
        std::vector<int> faces;
        for (int e = m.checked_edges_; e < E; ++e)
          for (int h : {2 * e, 2 * e + 1}) faces.push_back(m.ccbs_[m.hes_[h].ccb].face);
        for (int f = 1; f < m.num_faces(); ++f) faces.push_back(f);
        for (int f : faces) {
          if (f == 0) continue;
          std::vector<int> vs;
          for (HalfedgeHandle h : m.boundary_halfedges(FaceHandle(f))) vs.push_back(m.hes_[h.i].origin);
          for (int u : vs)
            for (int v : vs) {
              if (u >= v) continue;
              const Vec2 a = m.verts_[u].p, b = m.verts_[v].p;
              for (int e = 0; e < E; ++e) {
                const Curve& c = m.edges_[e].curve;
                if (!c.is_segment()) continue;
                const Vec2 s = c.source(), t = c.target();
                if (orient2d(a, b, s) * orient2d(a, b, t) < 0 && orient2d(s, t, a) * orient2d(s, t, b) < 0 &&
                    link_edge(m, u, v, Curve::segment(a, b), m.edges_[e].gens))
                  return true;
              }
            }
        }
        return false;
      }
      case Corruption::DuplicateEdge: {
        if (e_new < 0) return false;
        const ReceiverMesh::EdgeRec r = m.edges_[e_new];
        const int u = m.hes_[2 * e_new].origin, v = m.hes_[2 * e_new + 1].origin;
        return link_edge(m, u, v, r.curve, r.gens) || link_edge(m, v, u, r.curve.reversed(), r.gens);
      }
      case Corruption::BentSplit: {
        if (e_new < 0 || !m.edges_[e_new].curve.is_segment()) return false;
        const Curve c = m.edges_[e_new].curve;
        const Vec2 d = c.target() - c.source();
        m.split_edge(e_new, c.midpoint() + 0.25 * Vec2(-d.y(), d.x()));
        m.grid_add(e_new);  // its first part now leaves the cells it was listed in
        return true;
      }
      case Corruption::MisplacedHole: {
        // Faces on the sides of new edges (those a face split just changed), a hole of one moved
        // to another.
        std::vector<int> faces;
        for (int e = m.checked_edges_; e < E; ++e)
          for (int h : {2 * e, 2 * e + 1}) faces.push_back(m.ccbs_[m.hes_[h].ccb].face);
        for (int f = m.checked_faces_; f < m.num_faces(); ++f) faces.push_back(f);
        std::sort(faces.begin(), faces.end());
        faces.erase(std::unique(faces.begin(), faces.end()), faces.end());
        for (int f : faces)
          for (int g : faces)
            if (f != g && f != 0 && g != 0 && !m.faces_[f].inner.empty()) {
              const int c = m.faces_[f].inner.back();
              m.remove_inner(c);
              m.add_inner(g, c);
              return true;
            }
        return false;
      }
      case Corruption::BadGenerators: {
        if (e_new < 0 || m.edges_[e_new].gens.empty()) return false;
        m.edges_[e_new].gens.push_back(m.edges_[e_new].gens.front());
        return true;
      }
      case Corruption::UnsortedTags: {
        for (int v = std::max(m.checked_vertices_, 0); v < V; ++v) {
          auto& t = m.verts_[v].tags;
          if (t.empty()) continue;
          t.push_back(t.front() - 1);
          return true;
        }
        return false;
      }
      case Corruption::WrongRotation: {
        // Unlink the new edge's half-edge h at its source u and link it after another half-edge
        // into u (a wrong predecessor).
        if (e_new < 0) return false;
        const int h = 2 * e_new, t = h + 1, u = m.hes_[h].origin;
        const int x = m.hes_[h].prev, b = m.hes_[t].next;
        if (x == t) return false;  // h is u's only edge
        int o = m.verts_[u].out;
        do {
          const int into = o ^ 1;
          if (into != x && into != t) {
            const int b2 = m.hes_[into].next;
            m.link(x, b);
            m.link(into, h);
            m.link(t, b2);
            return true;
          }
          o = m.hes_[o ^ 1].next;
        } while (o != m.verts_[u].out);
        return false;
      }
    }
    return false;
  }
};

}  // namespace penumbra

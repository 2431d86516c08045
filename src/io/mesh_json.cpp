#include "io/mesh_json.h"

#include "backprojection/incremental.h"

namespace penumbra {
namespace {

nlohmann::json vec3(const Vec3& p) { return {p.x(), p.y(), p.z()}; }

}  // namespace

nlohmann::json mesh_to_json(const DiscontinuityMesh& dm, const MeshBackprojections* bps) {
  const Scene& scene = dm.scene();
  nlohmann::json j;
  j["format"] = "penumbra-mesh";
  j["version"] = 1;
  j["scene"] = scene.source;
  j["emitters"] = nlohmann::json::array();
  for (const Emitter& e : scene.emitters) {
    nlohmann::json poly = nlohmann::json::array();
    for (const Vec3& v : e.outer()) poly.push_back(vec3(v));
    nlohmann::json em{{"name", e.name},
                      {"polygon", poly},
                      {"normal", vec3(e.normal)},
                      {"radiance", {e.radiance[0], e.radiance[1], e.radiance[2]}}};
    if (e.loops() > 1) {  // emitter vertex ids continue through the holes, in this order
      em["holes"] = nlohmann::json::array();
      for (int l = 1; l < e.loops(); ++l) {
        nlohmann::json h = nlohmann::json::array();
        for (const Vec3& v : e.loop(l)) h.push_back(vec3(v));
        em["holes"].push_back(h);
      }
    }
    j["emitters"].push_back(em);
  }
  j["receivers"] = nlohmann::json::array();
  std::vector<Vec2> line;
  for (const ReceiverRecord& r : dm.receivers()) {
    const ReceiverMesh& m = *r.mesh;
    const ReceiverFrame& fr = m.frame();
    const Polygon& p = scene.polygons[r.polygon];
    nlohmann::json rec;
    rec["polygon"] = r.polygon;
    rec["object"] = scene.objects[p.object].name;
    rec["emitter"] = r.emitter;
    nlohmann::json outline = nlohmann::json::array();
    for (VertexId v : p.vertices) outline.push_back(vec3(scene.vertices[v]));
    rec["outline"] = outline;
    rec["normal"] = vec3(r.normal);
    rec["area"] = p.area;
    nlohmann::json verts = nlohmann::json::array();
    for (int v = 0; v < m.num_vertices(); ++v) verts.push_back(vec3(fr.to_3d(m.point(VertexHandle(v)))));
    rec["vertices"] = verts;
    nlohmann::json edges = nlohmann::json::array();
    for (int e = 0; e < m.num_edges(); ++e) {
      const EdgeHandle eh(e);
      const HalfedgeHandle h = m.halfedge(eh);
      const GeneratorList& gens = m.generators(eh);
      nlohmann::json g = nlohmann::json::array();
      for (const Generator& x : gens)
        g.push_back({{"type", std::string(to_string(x.type))},
                     {"emitter", x.emitter},
                     {"ids", x.ids},
                     {"surface", x.surface},
                     {"maximal", x.maximal}});
      // The edge's type is that of its first non-boundary generator (boundary if none).
      SurfaceType type = gens.empty() ? SurfaceType::PolygonBoundary : gens.front().type;
      for (const Generator& x : gens)
        if (x.type != SurfaceType::PolygonBoundary) {
          type = x.type;
          break;
        }
      nlohmann::json ej = {
          {"vertices", {m.origin(h).i, m.target(h).i}}, {"type", std::string(to_string(type))}, {"generators", g}};
      if (m.curve(eh).is_arc()) {
        line.clear();  // polyline() appends
        m.curve(eh).polyline(line, 32);
        nlohmann::json pl = nlohmann::json::array();
        for (const Vec2& q : line) pl.push_back(vec3(fr.to_3d(q)));
        ej["polyline"] = pl;
      }
      edges.push_back(ej);
    }
    rec["edges"] = edges;
    nlohmann::json faces = nlohmann::json::array();
    for (int f = 1; f < m.num_faces(); ++f) {
      const FaceHandle fh(f);
      nlohmann::json fj = {{"class", face_class_name(m.face_class(fh))},
                           {"area", m.area(fh)},
                           {"interior_point", vec3(fr.to_3d(m.interior_point(fh)))},
                           {"penumbral_group", f < int(r.penumbral_group.size()) ? r.penumbral_group[f] : -1}};
      if (bps && bps->of(m, fh)) fj["backprojection"] = m.backprojection(fh);
      faces.push_back(fj);
    }
    rec["faces"] = faces;
    j["receivers"].push_back(rec);
  }
  if (bps && bps->method != BpMethod::None) {
    j["backprojection_method"] = to_string(bps->method);
    nlohmann::json table = nlohmann::json::array();
    for (int i = 0; i < bps->store.size(); ++i) {
      const FaceBackprojection& b = bps->store.at(i);
      nlohmann::json loops = nlohmann::json::array();
      for (int k = 0; k < b.loops(); ++k) {
        nlohmann::json l = nlohmann::json::array();
        for (int e = b.loop_begin(k); e < b.loop_end[k]; ++e)
          l.push_back({{"type", int(b.elements[e].type)},
                       {"a", b.elements[e].a},
                       {"b", b.elements[e].b},
                       {"text", to_string(b.elements[e])}});
        loops.push_back(l);
      }
      table.push_back({{"emitter", b.emitter}, {"loops", loops}, {"text", b.text()}});
    }
    j["backprojections"] = table;
  }
  return j;
}

// Table 2's EEE columns: Queue EEE (edges of the polygons in an edge's volume, per edge), EEE k
// (edges examined per edge), EEE Surf. and EEE Time; E_eEE apart.
static nlohmann::json eee_stats_json(const EeeCounts& c, bool timings) {
  const double q = c.queue ? double(c.queue) : 1.0;
  nlohmann::json j = {{"eeee",
                       {{"tagged_vertices", c.eeee_vertices},
                        {"tagged_triples", c.eeee_tagged_triples},
                        {"crossing_wedges", c.eeee_crossing_wedges},
                        {"surfaces", c.eeee_surfaces},
                        {"segments", c.eeee_segments}}},
                      {"nonemitter",
                       {{"edges_queued", c.queue},
                        {"queue_eee", double(c.candidates) / q},
                        {"eee_k", double(c.examined) / q},
                        {"quadrics", c.quadrics},
                        {"culled", c.culled},
                        {"surfaces", c.surfaces},
                        {"segments", c.eee_segments}}},
                      {"cast",
                       {{"surfaces", c.cast.surfaces},
                        {"polygons_tested", c.cast.polygons_tested},
                        {"pieces", c.cast.pieces},
                        {"events", c.cast.events}}},
                      {"arcs_inserted", c.arcs},
                      {"pieces_dropped", c.dropped}};
  if (timings) {
    j["eeee"]["time_s"] = c.time_eeee_s;
    j["nonemitter"]["time_s"] = c.time_eee_identify_s;
    j["cast"]["time_s"] = c.time_cast_s;
    j["insert_time_s"] = c.time_insert_s;
  }
  return j;
}

nlohmann::json stats_to_json(const MeshingStats& s, bool timings) {
  nlohmann::json ne = {
      {"vertices", s.nonemitter_ev_vertices},
      {"edges_examined", s.nonemitter_ev_edges_examined},
      {"ev_k",
       s.nonemitter_ev_vertices ? double(s.nonemitter_ev_edges_examined) / double(s.nonemitter_ev_vertices) : 0.0},
      {"surfaces", s.wedges_nonemitter_ev},
      {"segments", s.nonemitter_ev_segments}};
  nlohmann::json j = {{"n", s.n},
                      {"e", s.e},
                      {"emitters", s.emitters},
                      {"s", s.s},
                      {"receivers", s.receivers},
                      {"m_avg", s.m_avg},
                      {"m_max", s.m_max},
                      {"l_avg", s.l_avg},
                      {"p_avg", s.p_avg},
                      {"insertions", s.insertions},
                      {"wedges",
                       {{"emitter_vertex_edge", s.wedges_emitter_vertex_edge},
                        {"emitter_edge_vertex", s.wedges_emitter_edge_vertex},
                        {"maximal", s.wedges_maximal},
                        {"candidate_pairs", s.wedge_candidates}}},
                      {"eee", eee_stats_json(s.eee, timings)},
                      {"d0_segments", s.d0_segments},
                      {"horizon_segments", s.horizon_segments},
                      {"event_segments", s.event_segments},
                      {"grid", s.grid},
                      {"grid_resolution", s.grid_resolution}};
  if (timings) {
    ne["time_s"] = s.time_nonemitter_ev_s;
    ne["cast_time_s"] = s.time_nonemitter_ev_cast_s;
    j["time_s"] = s.time_s;
    j["time_breakdown_s"] = {{"grid_and_d0", s.time_grid_s},
                             {"wedges", s.time_wedges_s},
                             {"cast", s.time_cast_s},
                             {"insert", s.time_insert_s}};
  }
  j["nonemitter_ev"] = std::move(ne);
  return j;
}

}  // namespace penumbra

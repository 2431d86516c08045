// The mesh file (io/mesh_json.h, docs/MESH_FORMAT.md) read back. Written as text and parsed
// again it holds the same values (doubles round-trip exactly); its fields are those of the
// in-memory mesh it came from; and the arrangement its edges describe, rebuilt from the file
// alone with CGAL's Arrangement_2 over exact constructions, has the file's faces — one bounded
// face per listed face, holding its interior point, of its area — with penumbral groups that are
// the connected components of penumbra faces and classes read from the faces' lists.
#include <gtest/gtest.h>

#include <CGAL/Arr_naive_point_location.h>
#include <CGAL/Arr_segment_traits_2.h>
#include <CGAL/Arrangement_2.h>
#include <CGAL/Exact_predicates_exact_constructions_kernel.h>
#include <CGAL/Polygon_2.h>
#include <filesystem>
#include <functional>
#include <map>
#include <set>

#include "accel/ray_tracer.h"
#include "backprojection/classify.h"
#include "io/mesh_json.h"
#include "io/scene_loader.h"
#include "scene/builtin.h"
#include "test_paths.h"

namespace penumbra {
namespace {

using json = nlohmann::json;
using K = CGAL::Exact_predicates_exact_constructions_kernel;
using Arr = CGAL::Arrangement_2<CGAL::Arr_segment_traits_2<K>>;

Vec3 vec3(const json& j) { return {j[0].get<double>(), j[1].get<double>(), j[2].get<double>()}; }

struct Meshed {
  Scene scene;
  std::unique_ptr<RayTracer> tracer;
  DiscontinuityMesh dm;
  MeshBackprojections bps;
};

std::unique_ptr<Meshed> mesh_scene(Scene scene, const MeshingOptions& o) {
  auto m = std::make_unique<Meshed>();
  m->scene = std::move(scene);
  m->tracer = std::make_unique<RayTracer>(m->scene);
  m->dm = build_discontinuity_mesh(m->scene, o, nullptr);
  m->bps = compute_backprojections(m->dm, *m->tracer, BpMethod::Incremental, 0, nullptr);
  return m;
}

// Every field of the parsed file against the mesh it was written from.
void expect_fields_match(const json& j, const Meshed& m) {
  const Scene& s = m.scene;
  EXPECT_EQ(j.at("format"), "penumbra-mesh");
  EXPECT_EQ(j.at("version"), 1);
  EXPECT_EQ(j.at("scene"), s.source);
  ASSERT_EQ(j.at("emitters").size(), s.emitters.size());
  for (size_t k = 0; k < s.emitters.size(); ++k) {
    const json& e = j["emitters"][k];
    EXPECT_EQ(e.at("name"), s.emitters[k].name);
    ASSERT_EQ(e.at("polygon").size(), s.emitters[k].vertices.size());
    for (size_t i = 0; i < s.emitters[k].vertices.size(); ++i)
      EXPECT_EQ(vec3(e["polygon"][i]), s.emitters[k].vertices[i]);
    EXPECT_EQ(vec3(e.at("normal")), s.emitters[k].normal);
    for (int c = 0; c < 3; ++c) EXPECT_EQ(e.at("radiance")[c].get<double>(), s.emitters[k].radiance[c]);
  }
  ASSERT_EQ(j.at("receivers").size(), m.dm.receivers().size());
  for (size_t r = 0; r < m.dm.receivers().size(); ++r) {
    const ReceiverRecord& rec = m.dm.receivers()[r];
    const ReceiverMesh& mesh = *rec.mesh;
    const json& jr = j["receivers"][r];
    EXPECT_EQ(jr.at("polygon"), rec.polygon);
    EXPECT_EQ(jr.at("emitter"), rec.emitter);
    EXPECT_EQ(jr.at("object"), s.objects[s.polygons[rec.polygon].object].name);
    EXPECT_EQ(vec3(jr.at("normal")), rec.normal);
    EXPECT_EQ(jr.at("area").get<double>(), s.polygons[rec.polygon].area);
    ASSERT_EQ(jr.at("outline").size(), s.polygons[rec.polygon].vertices.size());
    for (size_t i = 0; i < s.polygons[rec.polygon].vertices.size(); ++i)
      EXPECT_EQ(vec3(jr["outline"][i]), s.vertices[s.polygons[rec.polygon].vertices[i]]);
    ASSERT_EQ(int(jr.at("vertices").size()), mesh.num_vertices());
    for (int v = 0; v < mesh.num_vertices(); ++v)
      EXPECT_EQ(vec3(jr["vertices"][v]), mesh.frame().to_3d(mesh.point(VertexHandle(v))));
    ASSERT_EQ(int(jr.at("edges").size()), mesh.num_edges());
    for (int e = 0; e < mesh.num_edges(); ++e) {
      const json& je = jr["edges"][e];
      const HalfedgeHandle h = mesh.halfedge(EdgeHandle(e));
      EXPECT_EQ(je.at("vertices")[0], mesh.origin(h).i);
      EXPECT_EQ(je.at("vertices")[1], mesh.target(h).i);
      const GeneratorList& gens = mesh.generators(EdgeHandle(e));
      ASSERT_EQ(je.at("generators").size(), gens.size());
      bool boundary_only = true;
      for (size_t g = 0; g < gens.size(); ++g) {
        const json& jg = je["generators"][g];
        EXPECT_EQ(jg.at("type"), std::string(to_string(gens[g].type)));
        EXPECT_EQ(jg.at("emitter"), gens[g].emitter);
        EXPECT_EQ(jg.at("ids").get<std::vector<int>>(), std::vector<int>(gens[g].ids.begin(), gens[g].ids.end()));
        EXPECT_EQ(jg.at("surface"), gens[g].surface);
        EXPECT_EQ(jg.at("maximal"), gens[g].maximal);
        boundary_only &= gens[g].type == SurfaceType::PolygonBoundary;
      }
      // The edge's type: its first generator that is not the polygon boundary.
      if (boundary_only)
        EXPECT_EQ(je.at("type"), "PolygonBoundary");
      else
        EXPECT_NE(je.at("type"), "PolygonBoundary");
      EXPECT_EQ(je.contains("polyline"), mesh.curve(EdgeHandle(e)).is_arc());
      if (je.contains("polyline")) {  // 33 points on the receiver's plane, from the first vertex to the second
        const json& pl = je["polyline"];
        EXPECT_EQ(pl.size(), 33u) << "receiver " << r << " edge " << e;
        EXPECT_EQ(vec3(pl.front()), vec3(jr["vertices"][mesh.origin(h).i])) << "receiver " << r << " edge " << e;
        EXPECT_EQ(vec3(pl.back()), vec3(jr["vertices"][mesh.target(h).i])) << "receiver " << r << " edge " << e;
        const Polygon& poly = s.polygons[rec.polygon];
        for (const json& p : pl)
          EXPECT_LE(std::abs(poly.normal.dot(vec3(p)) - poly.offset), 1e-9 * s.bounds().extent());
      }
    }
    ASSERT_EQ(int(jr.at("faces").size()), mesh.num_faces() - 1);
    for (int f = 1; f < mesh.num_faces(); ++f) {
      const json& jf = jr["faces"][f - 1];
      const FaceHandle fh(f);
      EXPECT_EQ(jf.at("class"), face_class_name(mesh.face_class(fh)));
      EXPECT_EQ(jf.at("area").get<double>(), mesh.area(fh));
      EXPECT_EQ(vec3(jf.at("interior_point")), mesh.frame().to_3d(mesh.interior_point(fh)));
      EXPECT_EQ(jf.at("penumbral_group"), rec.penumbral_group[f]);
      EXPECT_EQ(jf.at("backprojection"), mesh.backprojection(fh));
    }
  }
  EXPECT_EQ(j.at("backprojection_method"), "incremental");
  ASSERT_EQ(int(j.at("backprojections").size()), m.bps.store.size());
  for (int i = 0; i < m.bps.store.size(); ++i) {
    const FaceBackprojection& b = m.bps.store.at(i);
    const json& jb = j["backprojections"][i];
    EXPECT_EQ(jb.at("emitter"), b.emitter);
    EXPECT_EQ(jb.at("text"), b.text());
    ASSERT_EQ(int(jb.at("loops").size()), b.loops());
    for (int k = 0; k < b.loops(); ++k) {
      ASSERT_EQ(int(jb["loops"][k].size()), b.loop_end[k] - b.loop_begin(k));
      for (int e = b.loop_begin(k); e < b.loop_end[k]; ++e) {
        const json& je = jb["loops"][k][e - b.loop_begin(k)];
        EXPECT_EQ(je.at("type"), int(b.elements[e].type));
        EXPECT_EQ(je.at("a"), b.elements[e].a);
        EXPECT_EQ(je.at("b"), b.elements[e].b);
        EXPECT_EQ(je.at("text"), to_string(b.elements[e]));
      }
    }
  }
}

double face_area(const Arr::Face_const_handle& f) {
  auto ccb_area = [](Arr::Ccb_halfedge_const_circulator c) {
    CGAL::Polygon_2<K> p;
    auto h = c;
    do p.push_back(h->source()->point());
    while (++h != c);
    return p.area();
  };
  K::FT a = ccb_area(f->outer_ccb());
  for (auto h = f->holes_begin(); h != f->holes_end(); ++h) a += ccb_area(*h);  // holes run clockwise
  return CGAL::to_double(a);
}

// The arrangement of one receiver's edges, from the file alone (receivers with only segments):
// its bounded faces are the listed faces, and penumbra faces sharing an edge share a group.
// Returns the number of faces checked.
long expect_file_faces_are_the_arrangements(const json& jr, const json& table, const Scene& scene) {
  for (const json& je : jr["edges"])
    if (je.contains("polyline")) return 0;
  // A 2-D frame of the receiver's plane from the file: origin at the first outline vertex.
  const Vec3 n = vec3(jr["normal"]), o = vec3(jr["outline"][0]);
  const Vec3 u = (std::abs(n.x()) < 0.6 ? Vec3::UnitX() : Vec3::UnitY()).cross(n).normalized(), v = n.cross(u);
  auto to2 = [&](const json& p) {
    const Vec3 x = vec3(p) - o;
    return K::Point_2(x.dot(u), x.dot(v));
  };
  std::vector<Arr::X_monotone_curve_2> segs;
  for (const json& je : jr["edges"])
    segs.emplace_back(to2(jr["vertices"][je["vertices"][0].get<int>()]),
                      to2(jr["vertices"][je["vertices"][1].get<int>()]));
  Arr arr;
  CGAL::insert(arr, segs.begin(), segs.end());
  const std::string where = "receiver polygon " + std::to_string(jr["polygon"].get<int>()) + " emitter " +
                            std::to_string(jr["emitter"].get<int>());
  EXPECT_EQ(arr.number_of_vertices(), jr["vertices"].size()) << where << ": edges cross or touch away from vertices";
  EXPECT_EQ(arr.number_of_edges(), jr["edges"].size()) << where;
  EXPECT_EQ(arr.number_of_faces() - 1, jr["faces"].size()) << where;  // minus the unbounded face
  CGAL::Arr_naive_point_location<Arr> pl(arr);
  std::map<Arr::Face_const_handle, int> file_face;
  const double tol = 1e-9 * jr["area"].get<double>();
  for (int f = 0; f < int(jr["faces"].size()); ++f) {
    const json& jf = jr["faces"][f];
    const auto where_is = pl.locate(to2(jf["interior_point"]));
    const Arr::Face_const_handle* face = boost::get<Arr::Face_const_handle>(&where_is);
    if (!face || (*face)->is_unbounded()) {
      ADD_FAILURE() << where << " face " << f << ": its interior point is not inside a bounded face";
      continue;
    }
    EXPECT_TRUE(file_face.insert({*face, f}).second) << where << " face " << f << ": two listed faces in one";
    EXPECT_NEAR(face_area(*face), jf["area"].get<double>(), tol) << where << " face " << f;
    // The class is a reading of the lists (backprojection/classify.h).
    const json& loops = table[jf["backprojection"].get<int>()]["loops"];
    const Emitter& em = scene.emitters[jr["emitter"].get<int>()];
    bool whole = loops.size() == 1 && loops[0].size() == em.vertices.size();
    for (size_t i = 0; whole && i < loops[0].size(); ++i)
      whole = loops[0][i]["type"] == 1 && loops[0][i]["a"] == int(i);
    EXPECT_EQ(jf["class"], loops.empty() ? "umbra" : (whole ? "light" : "penumbra")) << where << " face " << f;
    EXPECT_EQ(jf["penumbral_group"].get<int>() >= 0, jf["class"] == "penumbra") << where << " face " << f;
  }
  // Penumbral groups: union of penumbra faces across shared edges, from the arrangement.
  std::vector<int> parent(jr["faces"].size());
  for (size_t i = 0; i < parent.size(); ++i) parent[i] = int(i);
  std::function<int(int)> find = [&](int x) { return parent[x] == x ? x : parent[x] = find(parent[x]); };
  auto is_penumbra = [&](int f) { return jr["faces"][f]["class"] == "penumbra"; };
  for (auto e = arr.edges_begin(); e != arr.edges_end(); ++e) {
    const auto a = file_face.find(e->face()), b = file_face.find(e->twin()->face());
    if (a == file_face.end() || b == file_face.end()) continue;
    if (is_penumbra(a->second) && is_penumbra(b->second)) parent[find(a->second)] = find(b->second);
  }
  std::map<int, int> group_of_root;  // connected component -> the file's group
  for (int f = 0; f < int(parent.size()); ++f) {
    if (!is_penumbra(f)) continue;
    const int g = jr["faces"][f]["penumbral_group"].get<int>();
    const auto [it, fresh] = group_of_root.insert({find(f), g});
    EXPECT_EQ(it->second, g) << where << " face " << f << ": one component, two groups";
  }
  std::set<int> groups;
  for (const auto& [root, g] : group_of_root)
    EXPECT_TRUE(groups.insert(g).second) << where << ": group " << g << " twice";
  return long(jr["faces"].size());
}

struct Checked {
  long faces = 0;  // faces matched with the arrangement of the file's edges
  long arcs = 0;   // conic edges (polylines) checked
};

void round_trip(Scene scene, const MeshingOptions& o, Checked& checked) {
  const auto m = mesh_scene(std::move(scene), o);
  const json j = mesh_to_json(m->dm, &m->bps);
  const std::string text = j.dump();
  const json back = json::parse(text);
  EXPECT_EQ(back, j) << m->scene.source << ": the parsed file differs from what was written";
  EXPECT_EQ(back.dump(), text);
  expect_fields_match(back, *m);
  for (const json& jr : back["receivers"]) {
    checked.faces += expect_file_faces_are_the_arrangements(jr, back["backprojections"], m->scene);
    for (const json& je : jr["edges"]) checked.arcs += je.contains("polyline");
  }
}

TEST(MeshJson, RoundTripAndArrangementOfTheFile) {
  Checked c;
  MeshingOptions o;  // D0, emitter and non-emitter EV: straight edges only (conics: the next test)
  o.eeee = o.eee = false;
  for (const char* name : {"simple", "table", "cornell"}) round_trip(make_builtin_scene(name), o, c);
  EXPECT_GT(c.faces, 300);
  std::printf("%ld faces matched with the arrangement of the file's edges\n", c.faces);
}

TEST(MeshJson, RoundTripWithConicEdgesOnSharedModel) {
  if (!std::filesystem::exists(testing::shared_dir() + "/scenes/peer-models/eee-test.obj"))
    GTEST_SKIP() << "needs ../shared/scenes";
  MeshingOptions o;
  o.eeee = o.eee = true;
  Checked c;
  round_trip(load_scene(testing::shared_dir() + "/scenes/peer-models/eee-test.obj"), o, c);
  round_trip(load_scene(testing::shared_dir() + "/scenes/peer-models/four-lights.obj"), MeshingOptions{}, c);
  EXPECT_GT(c.arcs, 10);
  EXPECT_GT(c.faces, 100);  // receivers without arcs, and four-lights' four emitters
  std::printf("%ld conic edges, %ld faces matched with the arrangement of the file's edges\n", c.arcs, c.faces);
}

}  // namespace
}  // namespace penumbra

// The filtered path of the explicit backprojection (backprojection/explicit_filtered.h) against
// the exact CGAL path (ExplicitBackprojector::set_filtered_path(false)), the oracle: the same
// signature (bp-element lists) and the same irradiance at every point, on random scenes (random
// convex lights, tilted; random triangles, bent quads, boxes standing on the floor, stacked,
// touching) and on degenerate ones probed at points of a dyadic grid (projected edges through
// emitter vertices, collinear and touching blockers, blockers hinged on the light, points on
// shadow boundaries). Each test also checks that the filtered path answered most points, so it
// fails if the filters stop deciding.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>

#include "accel/ray_tracer.h"
#include "backprojection/explicit.h"
#include "scene/builder.h"
#include "scene_fixtures.h"

namespace penumbra {
namespace {

using testing::rect_z;

struct Paths {
  Scene scene;
  std::unique_ptr<RayTracer> rt;
  std::unique_ptr<ExplicitBackprojector> filtered, exact;
  explicit Paths(Scene s) : scene(std::move(s)) {
    rt = std::make_unique<RayTracer>(scene);
    filtered = std::make_unique<ExplicitBackprojector>(scene, *rt);
    exact = std::make_unique<ExplicitBackprojector>(scene, *rt);
    exact->set_filtered_path(false);
  }
  // Compares both paths at P; returns whether the filtered path answered.
  bool compare(const Vec3& P, const std::string& where) const {
    ExplicitBackprojector::Stats fs, es;
    const BackprojectionInstance a = filtered->compute(0, P, &fs);
    const BackprojectionInstance b = exact->compute(0, P, &es);
    EXPECT_EQ(es.filtered, 0);
    EXPECT_EQ(a.signature(), b.signature()) << where << " P = " << P.transpose() << "\nfiltered:\n"
                                            << describe(a, scene) << "exact:\n"
                                            << describe(b, scene);
    const Emitter& em = scene.emitters[0];
    const Vec3 n = Vec3::UnitZ();
    const double ia = irradiance(a, em, P, n)[0], ib = irradiance(b, em, P, n)[0];
    EXPECT_NEAR(ia, ib, 1e-9 * std::max(1.0, std::abs(ib))) << where << " P = " << P.transpose();
    return fs.filtered == 1;
  }
};

// A convex light of k vertices on a circle about (cx, cy, h), tilted, facing down.
std::vector<Vec3> random_light(std::mt19937& rng, int k, double h) {
  std::uniform_real_distribution<double> u(0, 1);
  std::vector<double> ang;
  for (int q = 0; q < k; ++q) ang.push_back(2 * M_PI * (q + 0.8 * u(rng)) / k);
  const double r = 0.5 + u(rng), cx = u(rng) - 0.5, cy = u(rng) - 0.5;
  const double tx = 0.3 * (u(rng) - 0.5), ty = 0.3 * (u(rng) - 0.5);  // tilt
  std::vector<Vec3> v;
  for (double a : ang) {
    const double x = r * std::cos(a), y = r * std::sin(a);
    v.emplace_back(cx + x, cy + y, h + tx * x + ty * y);
  }
  std::reverse(v.begin(), v.end());  // clockwise seen from above: facing down
  return v;
}

TEST(ExplicitFiltered, RandomScenesMatchTheExactPath) {
  int answered = 0, points = 0;
  for (int seed = 1; seed <= 24; ++seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<double> u(0, 1);
    SceneBuilder b("test:filtered-random");
    b.set_check_interpenetration(false);
    const ObjectId floor = b.add_object("floor", RGB::Constant(0.5), false);
    b.add_polygon(floor, rect_z(-8, 8, -8, 8, 0, false), "floor");
    b.add_emitter("light", random_light(rng, 3 + seed % 3, 4), RGB::Constant(3), "light");
    std::vector<std::pair<Vec3, Vec3>> tops;  // boxes' top faces: receivers too
    const int n = 1 + seed % 5;
    for (int k = 0; k < n; ++k) {
      const double x = 3 * (u(rng) - 0.5), y = 3 * (u(rng) - 0.5), z = 0.5 + 2.5 * u(rng);
      const ObjectId o = b.add_object("b" + std::to_string(k), RGB::Constant(0.5), false);
      switch ((seed + k) % 4) {
        case 0: {  // a triangle
          b.add_polygon(o,
                        {{x, y, z},
                         {x + u(rng) + 0.2, y + 0.3 * u(rng), z + 0.3 * (u(rng) - 0.5)},
                         {x + 0.3 * u(rng), y + u(rng) + 0.2, z + 0.3 * (u(rng) - 0.5)}},
                        "tri");
          break;
        }
        case 1: {  // two quads bent along a shared edge
          const double w = 0.3 + u(rng), d = 0.3 + u(rng), dz = 0.5 * (u(rng) - 0.5);
          b.add_polygon(o, {{x, y, z}, {x + w, y, z}, {x + w, y + d, z}, {x, y + d, z}}, "q0");
          b.add_polygon(o, {{x + w, y, z}, {x + 2 * w, y, z + dz}, {x + 2 * w, y + d, z + dz}, {x + w, y + d, z}},
                        "q1");
          break;
        }
        case 2: {  // a box standing on the floor, and one stacked on it (touching faces)
          const double w = 0.2 + 0.8 * u(rng), h = 0.3 + u(rng);
          b.add_box(o, Vec3(x, y, 0), Vec3(x + w, y + w, h), "box");
          const ObjectId o2 = b.add_object("s" + std::to_string(k), RGB::Constant(0.5), false);
          b.add_box(o2, Vec3(x, y, h), Vec3(x + 0.5 * w, y + w, h + 0.5), "stacked");
          tops.emplace_back(Vec3(x, y, h), Vec3(x + w, y + w, h));
          break;
        }
        default: {  // a floating box
          const double w = 0.2 + 0.6 * u(rng);
          b.add_box(o, Vec3(x, y, z), Vec3(x + w, y + 0.7 * w, z + 0.4 * w), "floating");
          break;
        }
      }
    }
    const Paths p(b.build());
    for (int q = 0; q < 40; ++q) {
      Vec3 P(6 * (u(rng) - 0.5), 6 * (u(rng) - 0.5), 0);
      if (!tops.empty() && q % 4 == 0) {  // on a box top (its neighbours' edges are collinear from P)
        const auto& t = tops[size_t(q / 4) % tops.size()];
        P = Vec3(t.first.x() + u(rng) * (t.second.x() - t.first.x()),
                 t.first.y() + u(rng) * (t.second.y() - t.first.y()), t.first.z());
      }
      answered += p.compare(P, "seed " + std::to_string(seed));
      ++points;
    }
  }
  // Random points are generic: the filters decide nearly all of them.
  EXPECT_GT(answered, points * 9 / 10) << answered << " of " << points;
}

// Degenerate scenes: every coordinate dyadic, so points of the grid sit exactly on event
// surfaces (a projected edge through an emitter vertex or along an emitter edge, blockers
// touching from P's view, coincident edges of touching objects).
TEST(ExplicitFiltered, DegenerateScenesMatchTheExactPath) {
  struct Case {
    const char* name;
    void (*build)(SceneBuilder&);
    double min_answered;  // fraction of the grid points the filtered path must answer
  };
  const Case cases[] = {
      {"touching quads",
       [](SceneBuilder& b) {  // two objects side by side in one plane: coincident edges
         const ObjectId a = b.add_object("a", RGB::Constant(0.5), false),
                        c = b.add_object("c", RGB::Constant(0.5), false);
         b.add_polygon(a, rect_z(0.5, 1, 0.5, 1.5, 2, false), "a");
         b.add_polygon(c, rect_z(1, 1.5, 0.5, 1.5, 2, false), "c");
       },
       0.85},
      {"stacked boxes",
       [](SceneBuilder& b) {
         const ObjectId a = b.add_object("a", RGB::Constant(0.5), false),
                        c = b.add_object("c", RGB::Constant(0.5), false);
         b.add_box(a, Vec3(0.5, 0.5, 0), Vec3(1.5, 1.5, 1), "a");
         b.add_box(c, Vec3(0.5, 0.5, 1), Vec3(1, 1.5, 2), "c");
       },
       0.85},
      {"edge through emitter vertices",
       [](SceneBuilder& b) {  // at z = 2 a quad's edges project (from grid points) onto emitter lines
         const ObjectId a = b.add_object("a", RGB::Constant(0.5), false);
         b.add_polygon(a, rect_z(0.5, 1, 0.5, 1, 2, false), "a");
         const ObjectId c = b.add_object("c", RGB::Constant(0.5), false);
         b.add_polygon(c, rect_z(1, 1.5, 1, 1.5, 2, false), "c");  // touches a at a corner
       },
       0.85},
      {"hinged on the light",
       [](SceneBuilder& b) {  // a wall hanging from the emitter's edge x = 2
         const ObjectId a = b.add_object("a", RGB::Constant(0.5), false);
         b.add_polygon(a, {{2, 0, 4}, {2, 2, 4}, {1.5, 2, 3}, {1.5, 0, 3}}, "a");
       },
       0.0},  // the filtered path leaves a blocker along an emitter edge to the exact one
      {"triangulated box",
       [](SceneBuilder& b) {  // coplanar triangles: shared diagonals
         const ObjectId a = b.add_object("a", RGB::Constant(0.5), false);
         const Vec3 lo(0.5, 0.5, 1), hi(1.5, 1.5, 2);
         const Vec3 c[8] = {{lo.x(), lo.y(), lo.z()}, {hi.x(), lo.y(), lo.z()}, {lo.x(), hi.y(), lo.z()},
                            {hi.x(), hi.y(), lo.z()}, {lo.x(), lo.y(), hi.z()}, {hi.x(), lo.y(), hi.z()},
                            {lo.x(), hi.y(), hi.z()}, {hi.x(), hi.y(), hi.z()}};
         const int quads[6][4] = {{0, 2, 3, 1}, {4, 5, 7, 6}, {0, 1, 5, 4}, {2, 6, 7, 3}, {0, 4, 6, 2}, {1, 3, 7, 5}};
         for (const auto& q : quads) {
           b.add_polygon(a, {c[q[0]], c[q[1]], c[q[2]]}, "t0");
           b.add_polygon(a, {c[q[0]], c[q[2]], c[q[3]]}, "t1");
         }
       },
       0.85},
  };
  for (const Case& c : cases) {
    SceneBuilder b(std::string("test:filtered-") + c.name);
    const ObjectId floor = b.add_object("floor", RGB::Constant(0.5), false);
    b.add_polygon(floor, rect_z(-6, 6, -6, 6, 0, false), "floor");
    b.add_emitter("light", rect_z(0, 2, 0, 2, 4, true), RGB::Constant(3), "light");
    c.build(b);
    const Paths p(b.build());
    int answered = 0, points = 0;
    for (int ix = -8; ix <= 16; ++ix)
      for (int iy = -8; iy <= 16; ++iy) {
        answered += p.compare(Vec3(0.25 * ix, 0.25 * iy, 0), c.name);
        ++points;
      }
    // Most grid points are not on an event surface of these scenes; of those beside one, the
    // filters decide the side of an emitter vertex on a projected edge's line, and of a
    // projected vertex on an emitter edge's line, by the exact orientation through P.
    EXPECT_GE(answered, c.min_answered * points) << c.name << ": " << answered << " of " << points;
    std::printf("%s: the filtered path answered %d of %d grid points\n", c.name, answered, points);
  }
}

}  // namespace
}  // namespace penumbra

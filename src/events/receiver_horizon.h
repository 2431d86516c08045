// Events on a receiver whose own plane cuts the emitter (a wall, a box's side, a chair leg
// beside the light; paper §3.2.1 in the degenerate case of NOTES §1's "face seen edge-on").
// Seen from a point P of receiver f, every edge lying in f's plane projects onto one line, the
// horizon where f's plane meets the emitter's; the part of the emitter behind f's plane is
// covered by the polygons beyond those edges, so the visible region's boundary runs along the
// horizon's chord through the emitter, named by the in-plane edge that the ray from P towards
// each point of the chord leaves f's plane patch through. The name changes where that ray passes
// through an end vertex v of such an edge, and at a chord end q (on emitter edge E) that is
// where P lies on the line from q through v, beyond v: the three lines E, a', b' (the edges at v)
// concurrent, the emitter-edge x vertex event of NOTES §2 with a' and b' collinear. The wedge
// (E, v) meets f's plane in that one ray, so wedge casting (which skips the polygons at v and
// sees the receiver edge-on) never puts it on f: these segments are made here, on f directly.
// Irradiance is the same on both sides (the boundary keeps its shape); the backprojection's
// bp-elements are not.
// Likewise an edge e of another polygon piercing f's plane at r: e' crosses the horizon at r',
// and r' passes the chord end q where P lies on the line from q through r, beyond r — the lines
// E, h' (the in-plane edge naming the horizon at q) and e' concurrent, an E_eEE event whose
// quadric degenerates into f's plane (the lines through q, h and e: those through q and r). Here
// the visible region's shape changes: a sliver between the horizon, E and e' appears.
// The same points also pass each other inside the chord: v' and r' where P lies on the line
// through v and r, beyond both (a', b', e' concurrent: the non-emitter EV event of (v, e), a name
// of the horizon moving past e'), and r1' and r2' on the line through r1 and r2 (e1', e2' and the
// horizon concurrent: EEE, the sliver between them flips). Both lines pass through f, never
// through a chord end.
#pragma once
#include <vector>

#include "events/contacts.h"
#include "events/voxel_grid.h"
#include "mesh/generator.h"
#include "scene/adjacency.h"
#include "scene/scene.h"

namespace penumbra {

struct HorizonSegment {
  Vec3 a, b;     // on receiver f, from the vertex's side
  Vec3 through;  // the vertex v, or the point r where the piercing edge meets f's plane (the farther one)
  Vec3 from;     // the point of the horizon the segment's line passes: a chord end, or inside the chord
  // EmitterEdgeVertex {E, v}, EeEE {E, h, e}, NonEmitterEV {v, e} or EEE {three scene edges, one
  // of them h}; surface id left to the caller
  Generator generator;
};

// The horizon events on receiver f for emitter k (empty when f's plane misses the emitter), in a
// deterministic order. `contacts` adds the in-plane edges of other objects resting on f; `grid`
// (may be null: every polygon) finds the edges piercing f's plane.
std::vector<HorizonSegment> receiver_horizon_events(const Scene& scene, const SceneAdjacency& adj,
                                                    const VoxelGrid* grid, EmitterId k, PolygonId f,
                                                    const std::vector<ContactSegment>& contacts);

}  // namespace penumbra

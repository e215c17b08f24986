#pragma once
// The one place that turns a connection into path_mis.h's balance-heuristic
// share. Every technique closes a path x_1 .. x_k by one connection: camera
// vertex x_i (i = 0: the camera itself) to light vertex y_j (the vertex
// x_{i+1}; the light side's y_j .. y_1 are x_{i+1} .. x_k). Each side stores
// the densities that do not depend on the connection on its vertices
// (CameraPath::Rec pc and pl, LightVertex pl and pc_rev); the connection
// sets the four that do (Joint) and the last-vertex strategies' pc_C;
// mis_path() assembles the MisPath whose share(t) is the weight.
//   C (integrator.cpp)     i = k - 1, j = 1: y_1 is the camera path's x_k;
//   X (bidir_connect.cpp)  1 <= i, j;
//   L (light_tracer.cpp)   i = 0.
// join_share_closed() is the joins' fast route for short paths: the same
// share from CameraPath::below and SubpathRef::above (running sums of the
// fixed densities), O(1) per join instead of O(k);
// tests/pathtracer/test_path_share.cpp holds it equal to MisPath::share.
#include "pathtracer/light_subpath.h"
#include "pathtracer/path_vertex.h"

namespace bs::pt {

// A connection's edge, built once per connection: unit direction from its
// camera-side vertex to its light-side one, length and transmittance, and the
// directional factors (phase values) at its two ends along the path.
struct PathEdge {
  Vec3 d;
  double t = 0;    // length
  double T = 0;    // transmittance along it
  double f_x = 0;  // at the camera-side end x_i, toward d
  double f_y = 0;  // at the light-side end, between its incoming light and -d
};

// The densities a connection of x_i to y_j sets (path_mis.h's volume measure).
struct Joint {
  double pl_i1 = 0;  // pl_{i-1}: x_{i-1} as the light walk reaches it after y_j, x_i (i >= 2)
  double pl_i = 0;   // pl_i: x_i as the light walk reaches it from y_j (i >= 1)
  double pc_y = 0;   // pc_{i+1}: y_j as the camera walk reaches it from x_i (j >= 2)
  double pc_y1 = 0;  // pc_{i+2}: y_{j-1} as the camera walk reaches it after x_i, y_j (j >= 3)
  double pc_C = 0;   // the camera's last-vertex strategies' density of y_1 = x_k
};

// Joint's pl_i1 and pl_i for camera vertex x_i (i >= 1) joined along edge e.
inline void set_camera_end(Joint& c, const CameraPath& cp, int i, const PathEdge& e) {
  const CameraPath::Rec& r = cp.rec[i];
  c.pl_i = vertex_density(e.f_y, r.sr, e.T, e.t);
  if (i >= 2) c.pl_i1 = vertex_density(e.f_x, cp.rec[i - 1].sr, r.T_back, r.d_back);
}

// The light side of a path: a stored subpath's y_j .. y_1, or (sub null,
// j = 1) the camera path's own last vertex, of light density pl_y1.
struct LightEnd {
  const SubpathRef* sub = nullptr;
  int j = 1;
  double pl_y1 = 0;  // with sub null: pl_k
};

// The path of camera side x_1 .. x_i (cp; null for i = 0), light side y and
// connection c (i + y.j <= kMaxMisVertices), F and joins as MisPath's; its
// share(t) is technique t's weight (X_i: t = i, C: t = k, L: t = 0).
MisPath mis_path(const CameraPath* cp, int i, const LightEnd& y, const Joint& c, double F, bool joins);

// mis_path(..).share(i) for a join (technique X, every X allowed: i + j <= kMaxJoinVertices,
// F = cp.F), from cp.below (valid to i - 2) and sub.above.
double join_share_closed(const CameraPath& cp, int i, const SubpathRef& sub, int j, const Joint& c);

}  // namespace bs::pt

#pragma once
// The camera-side path tracer: free-flight sampling, phase / cosine sampling,
// Russian roulette, and at every vertex the last scattering vertex before each
// beam drawn by several strategies combined with the balance heuristic:
//   dist  next-event estimation at the free-flight vertex,
//   eq    equiangular point on the segment,
//   bp    beam-profile point on the segment,
//   line  point sampled on the beam, connected to the vertex (beam_line.h).
// Surface vertices use next-event estimation to each beam (shadow rays only
// when there is geometry). Pencil beams (B_l = 0) are reached by line and by
// their surface spot. The camera's own connection to the beams is light
// tracing (splat.h), MIS-weighted against the camera rays' strategies.
// Multiple scattering in the medium is shared with light subpaths, connected
// to the camera (light_tracer.h) or joined to the camera path's vertices
// (bidir_connect.cpp), by the whole-path balance heuristic of path_mis.h.
//
// Guiding (options.h): with the camera walk guided (cguide), its directions
// at medium vertices come from guided_direction.h's mixture, and every
// camera-walk density of path_mis.h is that mixture's (the light side asks
// camera_guide() and medium_vertex() for it). With the light walk guided
// (lguide, light_walk.h) only the light subpaths' throughput sees the
// mixture; path_mis.h keeps the phase function's densities for them.
// Light subpaths come from the pass's shared pool (join_pool.h) or, as in
// pt-2, from each camera path's own stream; connections that face away from
// each other go through join_thinning.h's roulette.
//
// Radiance is per the beam powers as given (W / (m^2 sr)).
#include <vector>

#include "pathtracer/beam_line.h"
#include "pathtracer/join_resample.h"
#include "pathtracer/join_thinning.h"
#include "pathtracer/light_subpath.h"
#include "pathtracer/path_share.h"
#include "pathtracer/path_vertex.h"
#include "pathtracer/tracing_context.h"

namespace bs::pt {

// The output channels of one estimate. "medium" / "surface": the first
// scattering event seen from the eye (the last before the eye along the
// light's way) happened in the medium / on a surface. "single": exactly one
// scattering event (medium or surface) on the path; "multiple": more.
struct Channels {
  double total = 0, medium = 0, surface = 0, single = 0, multiple = 0;
  void add(double v, bool first_medium, int events) {
    total += v;
    (first_medium ? medium : surface) += v;
    (events == 1 ? single : multiple) += v;
  }
  static constexpr int kCount = 5;
  double operator[](int i) const { return i == 0 ? total : i == 1 ? medium : i == 2 ? surface : i == 3 ? single : multiple; }
};
inline const char* channel_name(int i) {
  static const char* n[] = {"total", "medium", "surface", "single", "multiple"};
  return n[i];
}

// Per-worker state of Integrator::trace(): large records that every path of
// one worker reuses (no allocation per path). The worker loop owns it and
// passes it in; each path sets what it reads before reading it.
struct TraceScratch {
  CameraPath cp;                  // the camera path's MIS record (path_vertex.h)
  std::vector<LightSubpath> own;  // the path's own light subpaths (no pool), one per beam
  std::vector<SubpathRef> subs;   // the subpaths the current vertex joins
  struct Mark { Vec3 x, w; double before, scale; };
  std::vector<Mark> marks;        // guide training: direction sampled at x, total before, q / (beta f)
  JoinResampler cand;             // resampled joins' candidates (join_resample.h)
};

class Integrator {
 public:
  // splats_per_pass: light-traced samples per pass and beam (splat.h), and
  // light_paths_per_pass: light subpaths per pass and beam (light_tracer.h,
  // 0 = none), for the balance heuristics of camera paths.
  // guide / light_guide: the walks' guides (field nullptr: phase sampling only).
  Integrator(const TracingContext& ctx, const std::vector<BeamLine>& lines, const Camera& cam, uint64_t splats_per_pass,
             uint64_t light_paths_per_pass, const CameraGuide& guide = {}, const LightGuide& light_guide = {});
  // One camera path for the primary ray (origin at the camera) of pixel
  // `pixel`, with the worker's scratch w. pool: the pass's light subpaths for the joins (join_pool.h);
  // without one each camera path traces its own, one per beam, from s.
  // record: if given, gets a camera-guide training sample (guide_field.h) per
  // medium vertex whose direction led to light: the direction, weighted by the
  // path's estimate of the radiance arriving along it over its density.
  Channels trace(const Ray& primary, Sampler& s, TraceScratch& w, const struct JoinPool* pool = nullptr,
                 uint64_t pixel = 0, std::vector<GuideSample>* record = nullptr) const;
  // Traces the pass's pool: per_beam subpaths per beam (join_pool.cpp); for
  // light tracing too (full_length: as long as light tracing's, not only the joins').
  void trace_join_pool(uint64_t seed, uint64_t pass, size_t per_beam, bool full_length, struct JoinPool& pool) const;

  // path_mis.h pc_C: the density of the camera path's last-vertex strategies
  // for y, beam l's scattering point, reached from medium vertex o: volume
  // measure for B_l > 0, per length along a pencil beam's axis; without
  // Russian roulette, as every MIS density of path_mis.h.
  double last_vertex_density(const PathVertex& o, const BeamLine& l, const Vec3& y) const;
  // Whether technique X (joins, bidir_connect.cpp) is on.
  bool joins() const { return joins_; }
  // Resampled joins' candidate subpaths per beam and camera vertex (0: off; join_resample.h).
  int join_candidates() const { return candidates_; }
  const CameraGuide& camera_guide() const { return guide_; }
  const JoinThinning& thinning() const { return thin_; }
  const LightGuide* light_guide() const { return light_guide_.field ? &light_guide_ : nullptr; }
  // A medium vertex at x with light leaving along wo, as the camera walk would
  // hold it (its direction density guided where the camera walk's is).
  PathVertex medium_vertex(const Vec3& x, const Vec3& wo) const {
    PathVertex v = PathVertex::medium(x, wo);
    if (guide_.field) v.gd.init(guide_.find(x), guide_.share, -wo, guide_.kappa_p);
    return v;
  }

 private:
  struct SegmentSamplers;  // per-beam eq / bp samplers of one segment
  struct Walk;             // the state of one camera walk (camera_walk.cpp)
  // trace()'s steps (camera_walk.cpp).
  void begin_walk(const Ray& primary, Sampler& s, TraceScratch& w, Walk& k) const;
  void segment_points(Walk& k, TraceScratch& w, Sampler& s, double t_hit, bool fm_next) const;
  bool next_vertex(Walk& k, TraceScratch& w, Sampler& s, const std::optional<SurfaceHit>& hit, bool fm_next) const;
  void set_survival(PathVertex& o) const;
  void join_at(Walk& k, TraceScratch& w, Sampler& s) const;
  bool next_direction(Walk& k, TraceScratch& w, Sampler& s, bool training) const;
  void emit_training(const Walk& k, const TraceScratch& w, std::vector<GuideSample>& record) const;
  void vertex_strategies(const PathVertex& o, const CameraPath& cp, Sampler& s, Channels& out,
                         bool first_medium) const;
  // Balance-heuristic contribution of medium point y lit by beam l (B_l > 0),
  // reached from o. Exactly one of `line` (y drawn on the beam) and `seg` (y
  // drawn on o's outgoing segment, whose samplers these are) is non-null.
  // rr: the stream of join_thinning.h's roulette on connections.
  double connect_medium(const PathVertex& o, const CameraPath& cp, const BeamLine& l, const Vec3& y,
                        const struct LinePoint* line, const SegmentSamplers* seg, Sampler& rr) const;
  // dist + eq + bp densities of y at distance t along ray r of o, segment [t0, t1] (t^2 dV).
  double segment_density(const PathVertex& o, const BeamLine& l, const Ray& r, double t0, double t1, double t,
                         double dist_pdf, const SegmentSamplers* seg) const;
  // The line strategy's density of y = light + s w (t^2 dV); beam_s1: the beam ray's first surface.
  double line_density(const PathVertex& o, const BeamLine& l, const Vec3& w, double s, double beam_s1, double t,
                      const LinePoint* line) const;
  double connect_pencil(const PathVertex& o, const CameraPath& cp, const BeamLine& l, const LinePoint& p) const;
  double connect_spot(const PathVertex& o, const PencilSpot& spot) const;
  double surface_nee(const PathVertex& x, const BeamLight& b) const;
  // C's share (path_mis.h) of the path closed by the edge e from o = x_{k-1}
  // to y = x_k: pl_k the light walk's density of y and pc_C the camera's. 1
  // when no other technique applies.
  double camera_share(const PathVertex& o, const CameraPath& cp, const PathEdge& e, double pl_k, double pc_C) const;
  // Technique X (bidir_connect.cpp): camera vertex o = x_i joined to the
  // vertices of per_beam light subpaths per beam, w.subs[b * per_beam + m],
  // each weighed 1 / per_beam; s: the stream of join_thinning.h's roulette.
  // With resampled joins (join_resample.h) w.subs holds join_candidates subpaths per beam instead.
  void join(const PathVertex& o, TraceScratch& w, int per_beam, Sampler& s, Channels& out) const;
  // join_resample.h: join_subpaths vertices per beam drawn from every vertex of
  // the per_beam candidate subpaths; cx, cw: o.x and -o.wo as floats.
  void resampled_join(const PathVertex& o, TraceScratch& w, int per_beam, const float* cx, const float* cw,
                      Sampler& s, Channels& out) const;
  // The densities the join of o = x_i to sub's y_j along e sets (path_share.h).
  Joint join_densities(const PathVertex& o, const CameraPath& cp, const SubpathRef& sub, size_t b, int j,
                       const PathEdge& e) const;
  // One join of o = x_i to vertex y_j of sub (beam b), its estimate times weight, with its MIS share.
  void join_vertex(const PathVertex& o, const CameraPath& cp, const SubpathRef& sub, size_t b, int j,
                   double weight, Channels& out) const;
  // One light subpath for the joins of beam b, from s (join_pool.cpp).
  void trace_join_subpath(size_t b, Sampler& s, LightSubpath& sub, int max_j) const;

  const TracingContext& ctx_;
  const std::vector<BeamLine>& lines_;
  const Camera& cam_;
  double n_splat_, n_light_;
  bool joins_ = false;
  CameraGuide guide_;
  JoinThinning thin_;
  LightGuide light_guide_;
  int candidates_ = 0;     // resampled joins' candidate subpaths per beam (0: off; join_resample.h)
  bool resample_ = false;  // candidates_ > 0
  JoinThinning ris_tab_;   // its phase table alone (join_resample.h's scores)
};

}  // namespace bs::pt

#pragma once
// Light tracing to the camera: points y on a beam (beam_line.h: direction by
// the beam profile, distance by equiangular sampling about the camera)
// connected to the camera and splatted onto the pixel y projects to, with the
// pixel's footprint density 1 / (pixel_area cos^3 theta) (camera.h).
//  - Pencil beams (B_l = 0): the only way to see their single scattering (a
//    line of measure zero that no camera ray hits). The distance is stratified
//    over the pass; the beam's surface spot is splatted deterministically.
//  - Gaussian beams: combined with the camera rays' own strategies by the
//    balance heuristic (integrator.cpp uses the same densities), so that the
//    noise stays bounded when the beam is narrower than a pixel.
#include <cstdint>
#include <vector>

#include "pathtracer/beam_line.h"

namespace bs::pt {

struct Splat {
  uint32_t pixel = 0;
  bool surface = false;   // channel: first scattering on a surface (else medium)
  bool multiple = false;  // channel: more than one scattering event (else single)
  double value = 0;       // contribution to the pixel's estimate for this pass
};

// A point y seen by the camera: the pixel it projects to and the terms of its connection.
struct CameraLink {
  uint32_t pixel = 0;
  double t = 0;       // camera -> y distance
  double cos3 = 0;    // cos^3 of the angle to the view axis
  double T = 0;       // transmittance camera -> y
  double t_end = 0;   // first surface along the camera ray through y (+inf: none)
  Vec3 d;             // unit, camera -> y
};
// False when y is outside the image, behind the camera or hidden by a surface.
bool link_to_camera(const TracingContext& ctx, const Camera& cam, const Vec3& y, CameraLink* c);

class Splatter {
 public:
  Splatter(const TracingContext& ctx, const Camera& cam, const BeamLine& line, uint64_t samples_per_pass);
  uint64_t chunks() const { return chunks_; }
  static constexpr uint64_t kChunk = 4096;
  // Appends the splats of chunk c of one pass (its own random stream).
  void run_chunk(uint64_t chunk, Sampler& s, std::vector<Splat>& out) const;

 private:
  bool link(const Vec3& y, CameraLink* c) const { return link_to_camera(ctx_, cam_, y, c); }
  double pencil_sample(uint64_t i, Sampler& s, uint32_t* pixel) const;
  double lobe_sample(Sampler& s, uint32_t* pixel) const;
  const TracingContext& ctx_;
  const Camera& cam_;
  const BeamLine& line_;
  uint64_t n_ = 0, chunks_ = 0;
  std::pair<double, double> pencil_extent_;
};

}  // namespace bs::pt

#pragma once
// Resampled joins (options.h join_candidates; technique X of path_mis.h,
// bidir_connect.cpp). On a side view of a forward scatterer almost every
// join of a camera vertex to a light vertex is worth nothing (the two phase
// values far from their peaks) and the rare one that faces both ways is a
// firefly; which one a camera vertex meets is the per-pixel noise. So each
// camera vertex x_i scans every vertex of M = join_candidates pool subpaths
// per beam, scores candidate m by a cheap bound of its join's contribution
//   w_m = ph(c_1) ph(c_2) exp(-sr_i t) / t^2
// (ph: join_thinning.h's table of the phase function's maxima over bins of
// the cosine; c_1, c_2 the cosines of the two scattering angles; sr_i =
// sigma_t rho(x_i); t = |y_j - x_i|), and joins R = join_subpaths of them,
// drawn with replacement from the defensive mixture
//   P(m) = (1 - eps) w_m / W + eps / N,   W = sum_m w_m, N candidates,
// each weighed 1 / (R M P(m)). Its expectation is (1/M) sum_m f_m share_m,
// exactly what joining all M subpaths uniformly gives, whatever w is: P > 0
// for every candidate (the eps part keeps it so where w underflows, or where
// exp(-sr_i t) misjudges a layered medium), and path_mis.h's shares are left
// as they are (they need only sum to one over the techniques of a path).
// Draws come from the camera path's own stream: the same for any thread count.
#include <algorithm>
#include <cmath>
#include <vector>

#include "pathtracer/options.h"
#include "pathtracer/tracing_context.h"

namespace bs::pt {

// The candidate subpaths per beam the joins resample from: options.h
// join_candidates, or for -1 (auto) where it was measured to pay; 0 = off.
// Needs the shared pool. Auto: nowhere yet. On the paper-like side view
// (80x60, 16 passes) 4 / 8 / 16 candidates lowered the per-pixel floor at
// equal passes by 4% / 7% / 12% (0.686 -> 0.600) but cost 1.9x / 2.5x / 3.3x
// the CPU time: the scan over every candidate vertex costs more than the
// choice of light vertex saves (the variance is mostly the camera walk's).
inline int resampled_join_candidates(const PathTracerOptions& opt, const TracingContext&) {
  return opt.join_candidates > 0 ? opt.join_candidates : 0;
}

class JoinResampler {
 public:
  static constexpr double kEps = 0.1;  // the uniform part of P
  struct Candidate {
    int sb = 0;       // subpath (beam-major index into the candidates' subpaths)
    int j = 0;        // its vertex y_j
    double w = 0;     // score, >= 0
    double cdf = 0;   // sum of the scores up to and including this one
  };
  void clear() { c_.clear(); }
  void add(int sb, int j, double w) {
    const double prev = c_.empty() ? 0.0 : c_.back().cdf;
    c_.push_back({sb, j, w, prev + w});
  }
  size_t size() const { return c_.size(); }
  const Candidate& operator[](size_t m) const { return c_[m]; }
  // P(m) of the mixture (uniform alone when the scores have no finite mass).
  double pmf(size_t m) const {
    const double n = static_cast<double>(c_.size()), W = c_.back().cdf;
    if (!(W > 0) || !std::isfinite(W)) return 1 / n;
    return (1 - kEps) * c_[m].w / W + kEps / n;
  }
  // A candidate drawn from P with uniform u in [0, 1) (call only when size() > 0).
  size_t sample(double u) const {
    const size_t n = c_.size();
    const double W = c_.back().cdf;
    const bool scored = W > 0 && std::isfinite(W);
    if (!scored || u < kEps) {
      const double v = scored ? u / kEps : u;
      return std::min(n - 1, static_cast<size_t>(v * static_cast<double>(n)));
    }
    const double target = (u - kEps) / (1 - kEps) * W;
    // The first candidate whose cdf exceeds target (zero-score ones are never hit).
    const auto it = std::upper_bound(c_.begin(), c_.end(), target,
                                     [](double t, const Candidate& c) { return t < c.cdf; });
    return std::min(n - 1, static_cast<size_t>(it - c_.begin()));
  }

 private:
  std::vector<Candidate> c_;
};

}  // namespace bs::pt

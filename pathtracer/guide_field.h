#pragma once
// The learned directional distribution of scattered radiance over space, for
// guiding the camera walk (guided_direction.h; Herholz et al. 2019, "Volume
// Path Guiding Based on Zero-Variance Random Walk Theory").
//
// What is learned: the light subpaths of light_walk.h are an analog
// simulation, so their vertices y_j (j >= 2: light scattered at least once),
// each weighted by its throughput beta_j / (sigma_t rho(y_j)), are samples of
// the scattered radiance L_s(y, w) over position and propagation direction w.
// A camera vertex x in a cell should therefore head into -w (toward where the
// light comes from) with a density like L_s(x, -w): each cell keeps a small
// mixture of von Mises-Fisher lobes (vmf.h) over camera-side directions
// d = -w, fitted by weighted EM (guide_fit.cpp). The uncollided beam (y_1) is
// left out: the last-vertex strategies of integrator.cpp already aim at it.
//
// Cells: a kd-tree over the training samples, split at the median of the
// longest axis until a leaf holds at most leaf_samples samples, so cells are
// small where light is dense (near the beam) and large where it is rare.
// Outside the samples' bounds a point falls into the nearest leaf.
//
// Everything is a pure function of the samples in their given order (which
// guide_train.cpp makes a pure function of scene, options and seed): the
// same on any thread count, and rebuilt identically on --resume.
#include <cstdint>
#include <vector>

#include "pathtracer/vmf.h"

namespace bs::pt {

// A mixture of at most kMaxLobes lobes over camera-side directions (1/sr).
struct VmfMixture {
  static constexpr int kMaxLobes = 8;
  int n = 0;
  VmfLobe lobe[kMaxLobes];
  double weight[kMaxLobes] = {};  // sum to 1
  double norm[kMaxLobes] = {};    // vmf_norm(lobe[k].kappa)
  double pdf(const Vec3& d) const {
    double p = 0;
    for (int k = 0; k < n; ++k) p += weight[k] * norm[k] * std::exp(lobe[k].kappa * (dot(lobe[k].mu, d) - 1));
    return p;
  }
  void finish() {  // caches the norms after the lobes are set
    for (int k = 0; k < n; ++k) norm[k] = vmf_norm(lobe[k].kappa);
  }
};

struct GuideSample {
  float x[3];  // position
  float d[3];  // unit camera-side direction (minus the light's propagation direction)
  float w;     // weight > 0 (radiance units, up to a constant)
};

struct GuideFitOptions {
  int leaf_samples = 4000;  // kd-tree leaves hold at most this many samples
  int min_samples = 64;     // leaves with fewer get no guide (phase sampling only)
  int lobes = 4;            // lobes per mixture (<= VmfMixture::kMaxLobes)
  int iterations = 10;      // EM iterations per leaf
};

class GuideField {
 public:
  GuideField() = default;
  // Builds the tree and fits every leaf (in parallel over leaves; the result
  // does not depend on the thread count). Consumes the samples.
  static GuideField fit(std::vector<GuideSample> samples, const GuideFitOptions& opt);
  // The mixture of the leaf containing x; nullptr where there is no guide.
  const VmfMixture* find(const Vec3& x) const {
    if (nodes_.empty()) return nullptr;
    int i = 0;
    while (nodes_[i].leaf < 0) {
      const Node& nd = nodes_[i];
      i = x[nd.axis] < nd.split ? nd.child : nd.child + 1;
    }
    const int l = nodes_[i].leaf;
    return mix_[l].n > 0 ? &mix_[l] : nullptr;
  }
  size_t leaves() const { return mix_.size(); }
  size_t guided_leaves() const;
  // Fits one mixture to n weighted samples (guide_fit.cpp); n == 0 gives n = 0 lobes.
  static VmfMixture fit_mixture(const GuideSample* s, size_t n, const GuideFitOptions& opt);

 private:
  struct Node {
    int axis = 0;       // split axis (inner nodes)
    double split = 0;   // x[axis] < split: child, else child + 1
    int child = -1;     // first of the two children (inner nodes)
    int leaf = -1;      // index into mix_ (leaves), -1 for inner nodes
  };
  std::vector<Node> nodes_;
  std::vector<VmfMixture> mix_;
};

}  // namespace bs::pt

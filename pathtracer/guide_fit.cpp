// GuideField (guide_field.h): the kd-tree over the training samples and the
// weighted EM fit of a von Mises-Fisher mixture per leaf (Banerjee et al.
// 2005, with the concentration's closed-form approximation). Both are
// sequential, deterministic functions of the samples in their given order;
// only the independent leaves are fitted in parallel.
#include <algorithm>
#include <array>

#include "core/util/parallel.h"
#include "pathtracer/guide_field.h"

namespace bs::pt {

namespace {

Vec3 dir_of(const GuideSample& s) { return {s.d[0], s.d[1], s.d[2]}; }

// Concentration from the mean resultant length rbar in [0, 1), shrunk toward
// 0 when the lobe rests on few (effective) samples, so that a handful of
// samples cannot make a needle.
double kappa_of(double rbar, double n_eff) {
  rbar *= n_eff / (n_eff + 2);
  rbar = std::clamp(rbar, 0.0, 0.9999);
  return std::min(5000.0, rbar * (3 - rbar * rbar) / (1 - rbar * rbar));
}

}  // namespace

VmfMixture GuideField::fit_mixture(const GuideSample* s, size_t n, const GuideFitOptions& opt) {
  VmfMixture m;
  double sw = 0, sw2 = 0;
  Vec3 mean;
  for (size_t i = 0; i < n; ++i) {
    sw += s[i].w, sw2 += double(s[i].w) * s[i].w;
    mean += dir_of(s[i]) * s[i].w;
  }
  if (n == 0 || !(sw > 0)) return m;
  const double n_eff = sw * sw / sw2;
  const int K = std::clamp(opt.lobes, 1, VmfMixture::kMaxLobes);
  // Initial means: the weighted mean direction, then greedily the sample
  // farthest from every mean so far (over a strided subset), all with one
  // moderate concentration and equal weights.
  m.n = K;
  m.lobe[0].mu = length(mean) > 1e-9 * sw ? normalize(mean) : Vec3{0, 0, 1};
  const size_t stride = std::max<size_t>(1, n / 512);
  for (int k = 1; k < K; ++k) {
    double best = -1;
    size_t arg = 0;
    for (size_t i = 0; i < n; i += stride) {
      double near = -2;
      for (int q = 0; q < k; ++q) near = std::max(near, dot(m.lobe[q].mu, dir_of(s[i])));
      if (1 - near > best) best = 1 - near, arg = i;
    }
    m.lobe[k].mu = dir_of(s[arg]);
  }
  for (int k = 0; k < K; ++k) {
    m.lobe[k].kappa = 5;
    m.weight[k] = 1.0 / K;
  }
  std::array<double, VmfMixture::kMaxLobes> logc{}, W{};
  std::array<Vec3, VmfMixture::kMaxLobes> R{};
  for (int it = 0; it < opt.iterations; ++it) {
    for (int k = 0; k < K; ++k) {
      logc[k] = std::log(m.weight[k] * vmf_norm(m.lobe[k].kappa));
      W[k] = 0;
      R[k] = Vec3{};
    }
    for (size_t i = 0; i < n; ++i) {  // E step and the M step's sums at once
      const Vec3 d = dir_of(s[i]);
      double lg[VmfMixture::kMaxLobes], top = -1e300;
      for (int k = 0; k < K; ++k) {
        lg[k] = logc[k] + m.lobe[k].kappa * (dot(m.lobe[k].mu, d) - 1);
        top = std::max(top, lg[k]);
      }
      double sum = 0;
      for (int k = 0; k < K; ++k) sum += (lg[k] = std::exp(lg[k] - top));
      const double wi = s[i].w / sum;
      for (int k = 0; k < K; ++k) {
        W[k] += wi * lg[k];
        R[k] += d * (wi * lg[k]);
      }
    }
    const double eps = 1e-3 / K;  // keeps every lobe alive and the weights positive
    for (int k = 0; k < K; ++k) {
      m.weight[k] = (W[k] / sw + eps) / (1 + K * eps);
      const double r = length(R[k]);
      if (r > 0) m.lobe[k].mu = R[k] / r;
      m.lobe[k].kappa = W[k] > 0 ? kappa_of(r / W[k], n_eff * W[k] / sw) : 0.0;
    }
  }
  m.finish();
  return m;
}

GuideField GuideField::fit(std::vector<GuideSample> samples, const GuideFitOptions& opt) {
  GuideField g;
  struct Range { size_t b, e; int depth; };
  std::vector<Range> range;  // per node
  g.nodes_.emplace_back();
  range.push_back({0, samples.size(), 0});
  std::vector<int> leaf_node;
  for (size_t i = 0; i < g.nodes_.size(); ++i) {  // breadth first; nodes_ grows
    const Range r = range[i];
    int axis = -1;
    double split = 0;
    if (r.e - r.b > static_cast<size_t>(opt.leaf_samples) && r.depth < 40) {
      float lo[3] = {1e30f, 1e30f, 1e30f}, hi[3] = {-1e30f, -1e30f, -1e30f};
      for (size_t j = r.b; j < r.e; ++j)
        for (int a = 0; a < 3; ++a) lo[a] = std::min(lo[a], samples[j].x[a]), hi[a] = std::max(hi[a], samples[j].x[a]);
      axis = 0;
      for (int a = 1; a < 3; ++a)
        if (hi[a] - lo[a] > hi[axis] - lo[axis]) axis = a;
      const size_t mid = r.b + (r.e - r.b) / 2;
      auto by = [axis](const GuideSample& p, const GuideSample& q) { return p.x[axis] < q.x[axis]; };
      std::nth_element(samples.begin() + r.b, samples.begin() + mid, samples.begin() + r.e, by);
      split = samples[mid].x[axis];
      // Left: strictly below the split, as find() sends x == split right.
      const auto it = std::stable_partition(samples.begin() + r.b, samples.begin() + r.e,
                                            [&](const GuideSample& p) { return p.x[axis] < split; });
      const size_t m = static_cast<size_t>(it - samples.begin());
      if (m == r.b || m == r.e) axis = -1;  // all on one side (ties): a leaf
      else {
        const int c = static_cast<int>(g.nodes_.size());
        g.nodes_[i].axis = axis;
        g.nodes_[i].split = split;
        g.nodes_[i].child = c;
        g.nodes_.emplace_back();
        g.nodes_.emplace_back();
        range.push_back({r.b, m, r.depth + 1});
        range.push_back({m, r.e, r.depth + 1});
      }
    }
    if (axis < 0) {
      g.nodes_[i].leaf = static_cast<int>(leaf_node.size());
      leaf_node.push_back(static_cast<int>(i));
    }
  }
  g.mix_.resize(leaf_node.size());
  parallel_for(leaf_node.size(), [&](size_t l) {
    const Range r = range[leaf_node[l]];
    if (r.e - r.b >= static_cast<size_t>(opt.min_samples)) g.mix_[l] = fit_mixture(&samples[r.b], r.e - r.b, opt);
  });
  return g;
}

size_t GuideField::guided_leaves() const {
  size_t c = 0;
  for (const VmfMixture& m : mix_) c += m.n > 0;
  return c;
}

}  // namespace bs::pt

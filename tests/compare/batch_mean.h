#pragma once
// The mean of `batches` Gaussian draws and the unbiased variance of that
// mean from the same draws, as a Monte Carlo method reports them (its
// variance_dof is batches - 1): the simulated inputs of the metrics tests.
#include <algorithm>
#include <random>

namespace bs::cmp::test {

inline void sample_batch_mean(std::mt19937_64& rng, std::normal_distribution<double>& gauss, double mean, double sigma,
                              int batches, float& out, float& var_of_mean) {
  double s = 0, s2 = 0;
  for (int k = 0; k < batches; ++k) {
    const double v = mean + sigma * gauss(rng);
    s += v;
    s2 += v * v;
  }
  const double mu = s / batches;
  out = static_cast<float>(mu);
  var_of_mean = static_cast<float>(std::max(0.0, (s2 - batches * mu * mu) / (batches - 1) / batches));
}

}  // namespace bs::cmp::test

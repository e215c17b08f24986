#pragma once
// No tool exits 0 with a non-finite number in its output. Every channel a tool
// writes is a value, its variance or an encoded reduction state (finite by
// construction), so every channel is checked. When one holds a NaN or an
// infinity the tool does not write its regular outputs (an old file under
// their names is left as it was): it writes the image as "<out>.nonfinite.exr"
// for debugging ("a/psi.exr" -> "a/psi.nonfinite.exr"), prints one line naming
// the count and the channel(s), and exits kExitNonFinite (3).
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "core/util/image.h"

namespace bs {

inline constexpr int kExitNonFinite = 3;

// Thrown by require_finite_output; run_tool (cli.h) prints it and exits 3.
class NonFiniteOutput : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// (channel, count of non-finite values) for each channel that has any, in
// channel order.
std::vector<std::pair<std::string, size_t>> nonfinite_channels(const Image& img);
std::string nonfinite_path(const std::string& out);
// Returns if every value of img is finite. Otherwise writes img to
// nonfinite_path(out) and throws NonFiniteOutput.
void require_finite_output(const Image& img, const std::string& out);

}  // namespace bs

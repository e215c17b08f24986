#pragma once
// One exception type for every refusal of bad input. Its message is one line
// naming the file, the field path and what is allowed; the mains print it and
// exit with kExitBadInput before any work starts.
#include <stdexcept>
#include <string>

namespace bs {

inline constexpr int kExitBadInput = 2;

class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace bs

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
  // Control characters (a newline inside a JSON key or a --set value) are
  // escaped, so the message stays one line whatever the input held.
  explicit InputError(const std::string& what) : std::runtime_error(one_line(what)) {}
  explicit InputError(const char* what) : InputError(std::string(what)) {}

  static std::string one_line(const std::string& s) {
    static const char* hex = "0123456789abcdef";
    std::string r;
    r.reserve(s.size());
    for (const char ch : s) {
      const unsigned char c = static_cast<unsigned char>(ch);
      if (c >= 0x20 && c != 0x7f) {
        r += ch;
      } else {
        r += "\\x";
        r += hex[c >> 4];
        r += hex[c & 15];
      }
    }
    return r;
  }
};

}  // namespace bs

#pragma once
// The refusal every hostile-EXR test expects: read_exr throws InputError
// and the message names the file.
#include <catch2/catch.hpp>

#include <string>

#include "core/util/error.h"
#include "core/util/image.h"

namespace bs::test {

inline void check_read_refused(const std::string& f) {
  try {
    (void)read_exr(f);
    FAIL("no error");
  } catch (const InputError& e) {
    INFO(e.what());
    CHECK(std::string(e.what()).find(f) != std::string::npos);
  }
}

}  // namespace bs::test

# libFuzzer targets (clang only: configure with -DBEAMSHAFT_FUZZ=ON
# -DCMAKE_CXX_COMPILER=clang++). Each runs for a bounded time as a ctest
# labelled "fuzz", starting from its corpus in tests/fuzz/corpus/<name>.
set(BS_FUZZ_SECONDS 20 CACHE STRING "Seconds each fuzz test runs")
# A fixed seed, so that a CI failure replays; vary it for campaigns.
set(BS_FUZZ_SEED 1 CACHE STRING "libFuzzer -seed for the fuzz tests")
foreach(name scene obj exr)
  add_executable(fuzz_${name} fuzz_${name}.cpp)
  target_compile_options(fuzz_${name} PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer,address,undefined)
  target_link_libraries(fuzz_${name} PRIVATE bs_core)
  # New inputs go to a scratch corpus in the build tree; the repository's
  # corpus is only read.
  file(MAKE_DIRECTORY ${CMAKE_BINARY_DIR}/fuzz-corpus-${name})
  add_test(NAME "fuzz: ${name}"
    COMMAND fuzz_${name} -seed=${BS_FUZZ_SEED} -max_total_time=${BS_FUZZ_SECONDS} -rss_limit_mb=4096 -timeout=10
            -max_len=65536 -artifact_prefix=${CMAKE_BINARY_DIR}/fuzz-${name}-
            ${CMAKE_BINARY_DIR}/fuzz-corpus-${name} ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name})
  set_tests_properties("fuzz: ${name}" PROPERTIES LABELS fuzz)
endforeach()

# photon_count: the photon-counting ground truth for Psi(z, r) (README.md).
add_library(bs_photon_count
  cyl_tally.cpp batch_tally.cpp transport.cpp photon_count.cpp photon_output.cpp photon_count_method.cpp
  reduction.cpp resume_state.cpp)
target_link_libraries(bs_photon_count PUBLIC bs_core)
add_executable(photon_count main.cpp)
target_link_libraries(photon_count PRIVATE bs_photon_count)
# Efficiency per bin on the issue's benchmark scene, against an analog baseline (bench/photon_count_bench.cpp).
add_executable(bench_photon_count ${CMAKE_SOURCE_DIR}/bench/photon_count_bench.cpp)
target_link_libraries(bench_photon_count PRIVATE bs_photon_count)
# No errno from sqrt/log: lets sqrt be one instruction (and the crossing loops vectorise);
# nothing here reads errno.
target_compile_options(bs_photon_count PRIVATE -fno-math-errno)

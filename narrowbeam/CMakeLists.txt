# narrowbeam: the approximations under test.
#   theory/  beam parameters along the axis (M0, M2, alpha, beta, r_th)
#   psi/     the three Psi models (single, direct, proposed), one per file
#   render/  the three image renderers, one per file
file(GLOB nb_sources CONFIGURE_DEPENDS theory/*.cpp psi/*.cpp render/*.cpp)
if(nb_sources)
# The proposed march's vector kernel (render/ms_kernel.h): AVX2 + FMA in this
# file only, chosen at run time by cpu_has_avx2_fma(); x86-64 GCC/Clang only.
set(nb_avx2 "${CMAKE_CURRENT_SOURCE_DIR}/render/ms_kernel_avx2.cpp")
set(nb_have_avx2 OFF)
if(CMAKE_SYSTEM_PROCESSOR MATCHES "x86_64|AMD64" AND CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  set(nb_have_avx2 ON)
  set_source_files_properties(${nb_avx2} PROPERTIES COMPILE_OPTIONS "-mavx2;-mfma")
else()
  list(REMOVE_ITEM nb_sources ${nb_avx2})
endif()
add_library(bs_narrowbeam ${nb_sources})
if(nb_have_avx2)
  target_compile_definitions(bs_narrowbeam PUBLIC BS_NB_HAVE_AVX2_KERNEL=1)
endif()
target_link_libraries(bs_narrowbeam PUBLIC bs_core)
add_executable(narrowbeam main.cpp)
target_link_libraries(narrowbeam PRIVATE bs_narrowbeam)
endif()

# --- render/ (helper nbr): the renderers include "render/..." and "theory/..."
# relative to this folder; the benchmark bench_narrowbeam_render lives in bench/.
if(TARGET bs_narrowbeam)
  target_include_directories(bs_narrowbeam PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
  add_executable(bench_narrowbeam_render ${CMAKE_SOURCE_DIR}/bench/narrowbeam_render_bench.cpp)
  target_link_libraries(bench_narrowbeam_render PRIVATE bs_narrowbeam)
  target_compile_definitions(bench_narrowbeam_render PRIVATE BS_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
endif()

# --- theory/ and psi/ (helper nbt) ---
if(TARGET bs_narrowbeam)
  # Pre-process time for n = 1e3 .. 1e7 axis samples, O(n) vs O(n^2), and the
  # three Psi models on a 200 x 200 grid (bench/narrowbeam_theory_bench.cpp).
  add_executable(bench_narrowbeam_theory ${CMAKE_SOURCE_DIR}/bench/narrowbeam_theory_bench.cpp)
  target_link_libraries(bench_narrowbeam_theory PRIVATE bs_narrowbeam)
  target_compile_definitions(bench_narrowbeam_theory PRIVATE BS_SOURCE_DIR_BENCH="${CMAKE_SOURCE_DIR}")
endif()
# The long tests check `single` against photon counting's order-1 tally
# (test_psi_single_pc_long.cpp) and against the path tracer, so
# test_narrowbeam_long links both; the test executables are made later
# (tests/), so the link is deferred to the end of the top-level CMakeLists.
function(bs_nb_long_test_links)
  foreach(lib bs_photon_count bs_pathtracer)
    if(TARGET test_narrowbeam_long AND TARGET ${lib})
      target_link_libraries(test_narrowbeam_long PRIVATE ${lib})
    endif()
  endforeach()
endfunction()
cmake_language(DEFER DIRECTORY ${CMAKE_SOURCE_DIR} CALL bs_nb_long_test_links)

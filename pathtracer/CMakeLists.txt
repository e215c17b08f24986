# pathtracer: the Embree volumetric path tracer, ground truth for images.
#   distance samplers (free flight / equiangular / beam profile), beam_line
#   (light-side points on the beam), integrator (camera paths + MIS), splat
#   (light tracing of single scattering), light_tracer (light subpaths for
#   multiple scattering, MIS'd with the camera paths), film (passes, variance, resume state),
#   pathtracer_method (the bs::Method), main (CLI), bench (efficiency table).
add_library(bs_pathtracer
  truncated_normal.cpp equiangular.cpp beam_profile.cpp options.cpp tracing_context.cpp beam_line.cpp
  integrator.cpp camera_walk.cpp path_share.cpp bidir_connect.cpp splat.cpp light_tracer.cpp film.cpp pathtracer_method.cpp
  guide_fit.cpp guide_train.cpp join_pool.cpp gaussian_phase_fast.cpp options_json.cpp pathtracer_description.cpp)
target_link_libraries(bs_pathtracer PUBLIC bs_core)
add_executable(pathtracer main.cpp)
target_link_libraries(pathtracer PRIVATE bs_pathtracer)
if(EXISTS ${CMAKE_SOURCE_DIR}/bench/pathtracer_bench.cpp)
  add_executable(bench_pathtracer ${CMAKE_SOURCE_DIR}/bench/pathtracer_bench.cpp)
  target_link_libraries(bench_pathtracer PRIVATE bs_pathtracer)
  target_compile_definitions(bench_pathtracer PRIVATE BS_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
endif()

add_library(bs_core
  quadrature.cpp gaussian_lobe.cpp phase.cpp phase_isotropic.cpp phase_hg.cpp phase_gaussian.cpp
  beam.cpp density.cpp table_index.cpp obj_reader.cpp medium.cpp camera.cpp geometry.cpp image.cpp image_exr.cpp image_png.cpp preview.cpp fileio.cpp
  parallel.cpp progress.cpp interrupt.cpp json_fields.cpp scene.cpp cli.cpp output_check.cpp)
target_include_directories(bs_core PUBLIC ${CMAKE_SOURCE_DIR} ${CMAKE_BINARY_DIR}/generated)
target_link_libraries(bs_core PUBLIC embree OpenEXR::OpenEXR PNG::PNG TBB::tbb
  nlohmann_json::nlohmann_json CLI11::CLI11 fmt::fmt tinyobjloader::tinyobjloader)

# bs_scene: validate a scene, print the effective scene and derived values.
add_executable(bs_scene tools/scene_main.cpp)
target_link_libraries(bs_scene PRIVATE bs_core)
# tests/core runs bs_scene on bad input: build it with the core tests. Deferred
# to the end of the top-level directory, where the test targets exist.
function(bs_core_tool_test_deps)
  if(TARGET test_core)
    add_dependencies(test_core bs_scene)
  endif()
endfunction()
cmake_language(DEFER DIRECTORY ${CMAKE_SOURCE_DIR} CALL bs_core_tool_test_deps)

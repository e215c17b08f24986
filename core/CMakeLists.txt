# Three rooms, each using only the ones before it: util (numbers, files, images,
# threads; knows no light), physics (media, phase functions, the beam), scene
# (the scene model, its parser, camera, geometry). cli.cpp and estimator.h, the
# conventions every tool and method shares, sit on top.
add_library(bs_core
  util/fileio.cpp util/image.cpp util/image_exr.cpp util/image_png.cpp util/interrupt.cpp util/json_path.cpp util/output_check.cpp util/parallel.cpp util/preview.cpp util/progress.cpp util/quadrature.cpp util/table_index.cpp
  physics/beam.cpp physics/density.cpp physics/gaussian_lobe.cpp physics/medium.cpp physics/phase.cpp physics/phase_gaussian.cpp physics/phase_hg.cpp physics/phase_isotropic.cpp
  scene/camera.cpp scene/geometry.cpp scene/json_fields.cpp scene/obj_reader.cpp scene/scene.cpp
  cli.cpp)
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

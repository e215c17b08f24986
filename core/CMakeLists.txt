add_library(bs_core
  quadrature.cpp gaussian_lobe.cpp phase.cpp phase_isotropic.cpp phase_hg.cpp phase_gaussian.cpp
  beam.cpp density.cpp medium.cpp camera.cpp geometry.cpp image.cpp fileio.cpp
  parallel.cpp progress.cpp interrupt.cpp json_fields.cpp scene.cpp cli.cpp)
target_include_directories(bs_core PUBLIC ${CMAKE_SOURCE_DIR} ${CMAKE_BINARY_DIR}/generated)
target_link_libraries(bs_core PUBLIC embree OpenImageIO::OpenImageIO OpenEXR::OpenEXR TBB::tbb
  nlohmann_json::nlohmann_json CLI11::CLI11 fmt::fmt tinyobjloader::tinyobjloader Eigen3::Eigen)

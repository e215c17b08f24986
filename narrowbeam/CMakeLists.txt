# narrowbeam: the approximations under test.
#   theory/  beam parameters along the axis (M0, M2, alpha, beta, r_th)
#   psi/     the three Psi models (single, direct, proposed), one per file
#   render/  the three image renderers, one per file
file(GLOB nb_sources CONFIGURE_DEPENDS theory/*.cpp psi/*.cpp render/*.cpp)
add_library(bs_narrowbeam ${nb_sources})
target_link_libraries(bs_narrowbeam PUBLIC bs_core)
add_executable(narrowbeam main.cpp)
target_link_libraries(narrowbeam PRIVATE bs_narrowbeam)

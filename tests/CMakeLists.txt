# Every C++ test is Catch2, registered one test case per ctest test.
# Labels: default run = everything without the "long" label;
#   ctest -L long  runs the long statistical checks before resolving an issue.
include(Catch)
add_library(bs_test_support STATIC support/stats.cpp support/catch_main.cpp)
target_include_directories(bs_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(bs_test_support PUBLIC bs_core Catch2::Catch2)

# bs_add_test_folder(NAME DIR LIBS...): one executable per folder of tests.
# Files named *_long.cpp go to a second executable labelled "long".
function(bs_add_test_exe name dir labels)
  add_executable(${name} ${ARGN})
  target_link_libraries(${name} PRIVATE bs_test_support ${BS_TEST_LIBS})
  target_compile_definitions(${name} PRIVATE BS_SOURCE_DIR="${CMAKE_SOURCE_DIR}" BS_BINARY_DIR="${CMAKE_BINARY_DIR}")
  catch_discover_tests(${name} TEST_PREFIX "${dir}: " PROPERTIES LABELS "${labels}" EXTRA_ARGS --rng-seed 1)
endfunction()
function(bs_add_test_folder name dir)
  set(BS_TEST_LIBS ${ARGN})
  file(GLOB all CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/*.cpp)
  set(short "")
  set(long "")
  foreach(f ${all})
    if(f MATCHES "_long\\.cpp$")
      list(APPEND long ${f})
    else()
      list(APPEND short ${f})
    endif()
  endforeach()
  if(short)
    bs_add_test_exe(${name} ${dir} "${dir}" ${short})
  endif()
  if(long)
    bs_add_test_exe(${name}_long ${dir} long ${long})  # one label: catch_discover_tests cannot pass a list
  endif()
endfunction()

bs_add_test_folder(test_core core)
foreach(part pathtracer photon_count narrowbeam compare)
  if(TARGET bs_${part})
    bs_add_test_folder(test_${part} ${part} bs_${part})
  endif()
endforeach()
# The extreme-case matrix runs every method there is.
set(bs_all_methods "")
foreach(part pathtracer photon_count narrowbeam compare)
  if(TARGET bs_${part})
    list(APPEND bs_all_methods bs_${part})
  endif()
endforeach()
bs_add_test_folder(test_extreme extreme ${bs_all_methods})
# Test-only: FLIP of two EXRs as JSON, for tests/python/test_flip_reference.py.
if(TARGET bs_compare)
  add_executable(flip_probe compare/tools/flip_probe.cpp)
  target_link_libraries(flip_probe PRIVATE bs_compare)
endif()
add_subdirectory(python)
if(BEAMSHAFT_FUZZ)
  add_subdirectory(fuzz)
endif()

# The accuracy regression suite: a small fixed sweep run cold against the
# baselines in tests/baselines/ (compare regress --update rewrites them).
if(TARGET compare)
  add_test(NAME "compare: regress" COMMAND compare regress --quiet --out ${CMAKE_BINARY_DIR}/regress-out)
  set_tests_properties("compare: regress" PROPERTIES LABELS "compare;regress" TIMEOUT 900)
endif()

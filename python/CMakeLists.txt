# beamshaft._core, the nanobind module under the Python package python/beamshaft.
# Built by the normal build when nanobind is importable by the project's venv
# (tests/python imports it from ${CMAKE_BINARY_DIR}/python), and by `pip install .`
# (scikit-build-core, pyproject.toml), which builds only this target.
find_package(Python 3.9 COMPONENTS Interpreter Development.Module)
if(Python_FOUND)
  execute_process(COMMAND "${Python_EXECUTABLE}" -m nanobind --cmake_dir
    OUTPUT_VARIABLE nanobind_ROOT OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET)
endif()
if(nanobind_ROOT)
  find_package(nanobind CONFIG QUIET)
endif()
if(NOT nanobind_FOUND)
  if(BEAMSHAFT_PYTHON_ONLY)
    message(FATAL_ERROR "BEAMSHAFT_PYTHON_ONLY: nanobind was not found for ${Python_EXECUTABLE}")
  endif()
  message(STATUS "beamshaft: no nanobind for ${Python_EXECUTABLE}; the Python module is not built")
  return()
endif()

nanobind_add_module(_core NB_STATIC src/module.cpp src/run_capture.cpp)
target_link_libraries(_core PRIVATE bs_compare)
target_include_directories(_core PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
# nanobind's headers are not ours: no -Wshadow/-Wpedantic reports from them.
if(TARGET nanobind-static)
  target_compile_options(nanobind-static PRIVATE -w)
  if(CMAKE_VERSION VERSION_GREATER_EQUAL 3.25)
    set_target_properties(nanobind-static PROPERTIES SYSTEM ON)
  endif()
endif()
# A shared module needs position-independent static libraries. The tools link
# the same libraries, so this applies to them too when the module is built
# (PIC changes no arithmetic: compare regress passes bit-identically with it).
foreach(lib bs_core bs_pathtracer bs_photon_count bs_narrowbeam bs_compare)
  if(TARGET ${lib})
    set_target_properties(${lib} PROPERTIES POSITION_INDEPENDENT_CODE ON)
  endif()
endforeach()

# The package importable from the build folder: the module beside copies of
# the pure-Python files (PYTHONPATH=${CMAKE_BINARY_DIR}/python).
set(bs_py_pkg ${CMAKE_BINARY_DIR}/python/beamshaft)
set_target_properties(_core PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${bs_py_pkg})
file(GLOB bs_py_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/beamshaft/*.py)
foreach(f ${bs_py_sources})
  get_filename_component(n ${f} NAME)
  configure_file(${f} ${bs_py_pkg}/${n} COPYONLY)
endforeach()

install(TARGETS _core LIBRARY DESTINATION beamshaft COMPONENT python)

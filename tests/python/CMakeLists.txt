# pytest suites (reports/, compare drivers), run with the project's venv.
set(BS_VENV_PY ${CMAKE_SOURCE_DIR}/.venv/bin/python)
file(GLOB bs_pytests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.py)
if(bs_pytests)
  add_test(NAME "python: pytest" COMMAND ${BS_VENV_PY} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}
           WORKING_DIRECTORY ${CMAKE_SOURCE_DIR})
  set_tests_properties("python: pytest" PROPERTIES LABELS python ENVIRONMENT "BS_BUILD_DIR=${CMAKE_BINARY_DIR}")
endif()

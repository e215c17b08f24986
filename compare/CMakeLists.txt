# compare: parameter sweeps of every method against the ground truths.
#   sweep.*     sweep file -> configurations (docs/sweep-format.md)
#   plan.*      configurations -> independent jobs with cache keys, and result rows (pure)
#   vocabulary.*  typed job roles and output kinds, one spelling each
#   reference_target.*  target-noise references: the cache answers the planner
#   reference_chunks.*  a reference as K chunk jobs and their merge
#   cache.*     one result file per job key, written atomically, validated on load
#   executor.*  runs missing jobs (in-process pool, or one job for run-job)
#   metrics.*   relative RMS, max, p95, noise floor (docs/compare-output.md)
#   collect.*   cache -> output folder with results.csv/json and the EXRs compared
#   output_folder.*  one writer per output folder (lock), no stale temporaries
#   make_reference.*  compare reference: one scene's reference in chunks
#   regress.*   the accuracy regression suite against tests/baselines/
#   score.*     an outside renderer's EXR against a reference (compare score)
#   flip.*      FLIP and HDR-FLIP, the perceptual image difference (Andersson et al.)
#   methods.cpp the only file that knows the concrete methods
#   external_method.*  a method outside beamshaft, run as a program per job
#   commands/   the compare tool's subcommands, one function each (main.cpp dispatches)
add_library(bs_compare hash.cpp vocabulary.cpp sweep.cpp plan.cpp reference_target.cpp reference_chunks.cpp cache.cpp executor.cpp metrics.cpp collect.cpp
  output_folder.cpp make_reference.cpp regress.cpp score.cpp diff.cpp external_method.cpp methods.cpp flip.cpp)
target_link_libraries(bs_compare PUBLIC bs_core)
target_compile_definitions(bs_compare PRIVATE BS_SOURCE_DIR="${CMAKE_SOURCE_DIR}")
# Link whichever method libraries exist, so compare builds while they are unfinished
# (BEAMSHAFT_COMPARE_METHODS=OFF builds compare with no real method at all).
option(BEAMSHAFT_COMPARE_METHODS "Link the real methods into compare" ON)
if(BEAMSHAFT_COMPARE_METHODS AND TARGET bs_pathtracer)
  target_link_libraries(bs_compare PUBLIC bs_pathtracer)
  target_compile_definitions(bs_compare PRIVATE BS_HAVE_PATHTRACER=1)
endif()
if(BEAMSHAFT_COMPARE_METHODS AND TARGET bs_photon_count)
  target_link_libraries(bs_compare PUBLIC bs_photon_count)
  target_compile_definitions(bs_compare PRIVATE BS_HAVE_PHOTON_COUNT=1)
endif()
if(BEAMSHAFT_COMPARE_METHODS AND TARGET bs_narrowbeam)
  target_link_libraries(bs_compare PUBLIC bs_narrowbeam)
  target_compile_definitions(bs_compare PRIVATE BS_HAVE_NARROWBEAM=1)
endif()
add_executable(compare main.cpp commands/common.cpp commands/sweep_commands.cpp commands/tool_commands.cpp)
target_link_libraries(compare PRIVATE bs_compare)
target_compile_definitions(compare PRIVATE BS_SOURCE_DIR="${CMAKE_SOURCE_DIR}")

# bench: filled in by its issue
# EXR write time and size per compression of each part, first write of a
# process (issue 19.2; bench/startup_bench.sh runs it).
add_executable(bench_exr_write exr_write_bench.cpp)
target_link_libraries(bench_exr_write PRIVATE bs_core)

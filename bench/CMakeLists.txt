# Google Benchmark kernels: built, never part of `make test`.
find_package(benchmark REQUIRED)
add_executable(bench_kernels bench_kernels.cpp)
target_link_libraries(bench_kernels PRIVATE grasp pipeline benchmark::benchmark)
fcgrasp_set_warnings(bench_kernels)

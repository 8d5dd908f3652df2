# Google Benchmark kernels: built, never part of `make test`.
find_package(benchmark REQUIRED)
add_executable(bench_kernels bench_kernels.cpp)
target_link_libraries(bench_kernels PRIVATE grasp pipeline benchmark::benchmark TBB::tbb)
fcgrasp_set_warnings(bench_kernels)

# Peer for the depth-frame steps, written plainly with PCL (scripts/bench_depth_peers.sh): built
# with the benchmarks, never part of `make test`, and independent of fcgrasp's libraries.
find_package(PCL 1.13 REQUIRED
             COMPONENTS common io filters segmentation sample_consensus search kdtree features)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgcodecs)
add_executable(peer_pcl_depth peer_pcl_depth.cpp)
target_include_directories(peer_pcl_depth SYSTEM PRIVATE ${PCL_INCLUDE_DIRS} ${OpenCV_INCLUDE_DIRS})
target_compile_definitions(peer_pcl_depth PRIVATE ${PCL_DEFINITIONS})
target_link_libraries(peer_pcl_depth PRIVATE ${PCL_LIBRARIES} opencv_core opencv_imgcodecs)
fcgrasp_set_warnings(peer_pcl_depth)

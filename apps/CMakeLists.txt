find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
# The commands as a library, so tests can use the grasp file reader and writer.
add_library(apps cmd_grasp.cpp cmd_verify.cpp cmd_bench.cpp bench_common.cpp bench_completion.cpp
    cmd_sample.cpp cmd_run.cpp cmd_render.cpp cmd_report.cpp cmd_batch.cpp)
target_link_libraries(apps PUBLIC grasp report pipeline CLI11::CLI11 nlohmann_json::nlohmann_json
                      PRIVATE TBB::tbb)
fcgrasp_set_warnings(apps)
add_executable(fcgrasp main.cpp)
target_link_libraries(fcgrasp PRIVATE apps)
fcgrasp_set_warnings(fcgrasp)
# report.html needs the viewer bundle at run time.
add_dependencies(fcgrasp viewer_bundle)
install(TARGETS fcgrasp RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

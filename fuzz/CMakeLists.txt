# libFuzzer targets for our input validation in front of PCL, OpenCV and yaml-cpp (`make fuzz`).
# Configured only with -DFCGRASP_FUZZ=ON and clang; the libraries get coverage instrumentation
# from the top-level CMakeLists.txt.
foreach(name fuzz_pcd fuzz_depth fuzz_config)
    add_executable(${name} ${name}.cpp)
    target_link_libraries(${name} PRIVATE pipeline)
    target_link_options(${name} PRIVATE -fsanitize=fuzzer)
    fcgrasp_set_warnings(${name})
endforeach()

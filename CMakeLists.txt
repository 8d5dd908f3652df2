cmake_minimum_required(VERSION 3.16)
# C is enabled because PCL's VTK dependency configures an MPI target that needs it.
project(fcgrasp VERSION 0.2.0 LANGUAGES C CXX)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
    set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

option(FCGRASP_BUILD_TESTS "Build the unit and end-to-end tests" ON)
option(FCGRASP_BUILD_BENCHMARKS "Build the Google Benchmark kernels" ON)
option(FCGRASP_SANITIZE "Build everything with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(FCGRASP_FUZZ "Build the libFuzzer targets in fuzz/ (needs clang)" OFF)
option(FCGRASP_BUILD_PYTHON "Build the Python module (needs pybind11; never with sanitizers or fuzzing)" ON)

if(FCGRASP_SANITIZE)
    add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer
                        -fno-sanitize-recover=undefined)
    add_link_options(-fsanitize=address,undefined)
endif()
if(FCGRASP_FUZZ)
    if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
        message(FATAL_ERROR "FCGRASP_FUZZ needs clang (libFuzzer): -DCMAKE_CXX_COMPILER=clang++")
    endif()
    # Coverage instrumentation for the libraries; fuzz/ links the targets with -fsanitize=fuzzer.
    add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer
                        -fno-sanitize-recover=undefined)
    add_link_options(-fsanitize=address,undefined)
endif()

include(cmake/warnings.cmake)
include(GNUInstallDirs)

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(TBB REQUIRED)
find_package(Qhull REQUIRED)

add_subdirectory(grasp)
add_subdirectory(geometry)
add_subdirectory(hand)
add_subdirectory(io)
# report.html's viewer (three.js, bundled with esbuild from npm) before report, which embeds it.
add_subdirectory(viewer)
add_subdirectory(filters)
add_subdirectory(report)
add_subdirectory(pipeline)
add_subdirectory(apps)
if(FCGRASP_BUILD_PYTHON AND NOT FCGRASP_SANITIZE AND NOT FCGRASP_FUZZ)
    add_subdirectory(python)
endif()

if(FCGRASP_BUILD_TESTS)
    enable_testing()
    add_subdirectory(tests)
endif()
if(FCGRASP_BUILD_BENCHMARKS)
    add_subdirectory(bench)
endif()
if(FCGRASP_FUZZ)
    add_subdirectory(fuzz)
endif()

# Exported package: find_package(fcgrasp) gives fcgrasp::grasp.
include(CMakePackageConfigHelpers)
install(EXPORT fcgraspTargets NAMESPACE fcgrasp::
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/fcgrasp)
configure_package_config_file(cmake/fcgraspConfig.cmake.in
        ${CMAKE_BINARY_DIR}/fcgraspConfig.cmake
        INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/fcgrasp)
write_basic_package_version_file(${CMAKE_BINARY_DIR}/fcgraspConfigVersion.cmake
        COMPATIBILITY SameMajorVersion)
install(FILES ${CMAKE_BINARY_DIR}/fcgraspConfig.cmake ${CMAKE_BINARY_DIR}/fcgraspConfigVersion.cmake
        DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/fcgrasp)

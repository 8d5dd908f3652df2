# Sources (generated shapes, meshes, files) and I/O feeding the grasp search.
find_package(PCL 1.13 REQUIRED COMPONENTS common io)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgcodecs imgproc)
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(OpenSSL REQUIRED)
# The one atomic file writer, a target of its own because report (added before pipeline, and
# linked by it) writes through it too.
add_library(atomic_file io/atomic_file.cpp)
target_include_directories(atomic_file PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(atomic_file PUBLIC grasp)
fcgrasp_set_warnings(atomic_file)

add_library(pipeline
    sources/torus.cpp
    sources/pose.cpp
    sources/scan.cpp
    sources/depth.cpp
    sources/image_check.cpp
    io/pcd.cpp
    io/pcd_header.cpp
    io/cloud_pcd.cpp
    io/grasp_json.cpp
    io/grasps_ply.cpp
    yaml_access.cpp
    registry.cpp
    config.cpp
    source.cpp
    runner.cpp
    output_folder.cpp
    optional_output.cpp
    provenance.cpp
    default_config.cpp
)
target_include_directories(pipeline PUBLIC ${PROJECT_SOURCE_DIR})
# PCL is PUBLIC (its imported targets carry their include directories, as SYSTEM) so that tests
# can write reference PCD files with PCL itself; the pipeline headers do not include PCL.
# filters is PUBLIC for the Cloud type in the sources' headers; OpenCV is PUBLIC so that tests
# can write images with it; report and atomic_file for the writers of the outputs.
target_link_libraries(pipeline
    PUBLIC grasp filters report atomic_file pcl_io pcl_common opencv_core opencv_imgcodecs
           opencv_imgproc yaml-cpp nlohmann_json::nlohmann_json)
target_include_directories(pipeline SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
target_compile_definitions(pipeline PRIVATE ${PCL_DEFINITIONS} FCGRASP_VERSION="${PROJECT_VERSION}")
# SHA-256 of the input files for the provenance block of grasps.json.
target_link_libraries(pipeline PRIVATE OpenSSL::Crypto)
fcgrasp_set_warnings(pipeline)

# Sources (generated shapes, meshes, files) and I/O feeding the grasp search.
find_package(PCL 1.13 REQUIRED COMPONENTS common io)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgcodecs)
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
add_library(pipeline
    sources/torus.cpp
    sources/pose.cpp
    sources/scan.cpp
    sources/depth.cpp
    io/pcd.cpp
    io/cloud_pcd.cpp
    io/grasp_json.cpp
    registry.cpp
    config.cpp
    source.cpp
    runner.cpp
)
target_include_directories(pipeline PUBLIC ${PROJECT_SOURCE_DIR})
# PCL is PUBLIC (its imported targets carry their include directories, as SYSTEM) so that tests
# can write reference PCD files with PCL itself; the pipeline headers do not include PCL.
# filters is PUBLIC for the Cloud type in the sources' headers; OpenCV is PUBLIC so that tests
# can write images with it.
target_link_libraries(pipeline
    PUBLIC grasp filters pcl_io pcl_common opencv_core opencv_imgcodecs yaml-cpp
           nlohmann_json::nlohmann_json)
target_include_directories(pipeline SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
target_compile_definitions(pipeline PRIVATE ${PCL_DEFINITIONS})
fcgrasp_set_warnings(pipeline)

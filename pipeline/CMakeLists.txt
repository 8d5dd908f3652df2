# The stage registry, the YAML config, the runner, the output folder and provenance, and the
# sources (generated shapes, meshes, scans, depth images) feeding the grasp search.
find_package(OpenCV 4 REQUIRED COMPONENTS core imgcodecs imgproc)
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(OpenSSL REQUIRED)
add_library(pipeline
    sources/torus.cpp
    sources/analytic.cpp
    sources/pose.cpp
    sources/scan.cpp
    sources/depth.cpp
    yaml_access.cpp
    registry.cpp
    config.cpp
    source.cpp
    runner.cpp
    output_folder.cpp
    optional_output.cpp
    provenance.cpp
    default_config.cpp
    batch_manifest.cpp
    batch_summary.cpp
    ground_truth.cpp
)
target_include_directories(pipeline PUBLIC ${PROJECT_SOURCE_DIR})
# filters for the stages and geometry's Cloud; io for the file formats; report for the picture
# and grasps.ply; OpenCV is PUBLIC so that tests can write images with it.
target_link_libraries(pipeline
    PUBLIC grasp geometry hand io filters report opencv_core opencv_imgcodecs opencv_imgproc yaml-cpp
           nlohmann_json::nlohmann_json)
target_include_directories(pipeline SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
target_compile_definitions(pipeline PRIVATE FCGRASP_VERSION="${PROJECT_VERSION}")
# SHA-256 of the input files for the provenance block of grasps.json.
target_link_libraries(pipeline PRIVATE OpenSSL::Crypto)
fcgrasp_set_warnings(pipeline)

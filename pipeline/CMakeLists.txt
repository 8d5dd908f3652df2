# Sources (generated shapes, meshes, files) and I/O feeding the grasp search.
find_package(PCL 1.13 REQUIRED COMPONENTS common io)
add_library(pipeline
    sources/torus.cpp
    sources/mesh.cpp
    io/pcd.cpp
)
target_include_directories(pipeline PUBLIC ${PROJECT_SOURCE_DIR})
# PCL is PUBLIC (its imported targets carry their include directories, as SYSTEM) so that tests
# can write reference PCD files with PCL itself; the pipeline headers do not include PCL.
target_link_libraries(pipeline PUBLIC grasp pcl_io pcl_common)
target_compile_definitions(pipeline PRIVATE ${PCL_DEFINITIONS})
fcgrasp_set_warnings(pipeline)

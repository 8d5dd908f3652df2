# Sources (generated shapes, meshes, files) and I/O feeding the grasp search.
find_package(PCL 1.13 REQUIRED COMPONENTS common io)
add_library(pipeline
    sources/torus.cpp
    sources/mesh.cpp
    io/pcd.cpp
)
target_include_directories(pipeline PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(pipeline PUBLIC grasp PRIVATE ${PCL_LIBRARIES})
target_include_directories(pipeline SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
target_compile_definitions(pipeline PRIVATE ${PCL_DEFINITIONS})
fcgrasp_set_warnings(pipeline)

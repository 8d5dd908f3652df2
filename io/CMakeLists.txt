# File formats: PCD (our header and data checks in front of PCL), the one PLY reader (meshes and
# point sets), OBJ and STL meshes, scan files, grasp files (JSON), encoded image headers and the
# one atomic file writer. Geometry, PCL io, nlohmann_json.
find_package(PCL 1.13 REQUIRED COMPONENTS common io)
find_package(nlohmann_json 3 REQUIRED)
add_library(io
    text_lines.cpp
    ply.cpp
    mesh_builder.cpp
    mesh_file.cpp
    obj.cpp
    stl.cpp
    pcd_header.cpp
    pcd.cpp
    cloud_pcd.cpp
    scan_file.cpp
    grasp_json.cpp
    image_check.cpp
    atomic_file.cpp
)
target_include_directories(io PUBLIC ${PROJECT_SOURCE_DIR})
# PCL is PUBLIC (its imported targets carry their include directories, as SYSTEM) so that tests
# can write reference PCD files with PCL itself.
target_link_libraries(io PUBLIC geometry pcl_io pcl_common nlohmann_json::nlohmann_json)
target_compile_definitions(io PRIVATE ${PCL_DEFINITIONS})
fcgrasp_set_warnings(io)

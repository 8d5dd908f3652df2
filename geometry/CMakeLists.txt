# Geometry: the Cloud (named attribute arrays, sensors, the pipeline context), the kd-tree, the
# Embree scene, triangle meshes (orientation by Embree votes, area sampling), depth rendering,
# reachability and the one shortest-round-trip number formatter. Eigen, Embree and TBB.
find_package(embree 3 REQUIRED)
add_library(geometry
    cloud.cpp
    knn_tree.cpp
    raycast_scene.cpp
    triangle_mesh.cpp
    render_depth.cpp
    reachability.cpp
    orientation_graph.cpp
    range_buffer.cpp
    table_scene.cpp
    number_text.cpp
)
target_include_directories(geometry PUBLIC ${PROJECT_SOURCE_DIR})
# grasp for InputError and SurfacePoints.
target_link_libraries(geometry PUBLIC grasp Eigen3::Eigen embree TBB::tbb)
fcgrasp_set_warnings(geometry)

# Pipeline stages: each a Params struct, a contract and one const run(). Geometry, io (the mesh
# file of orient_normals), PCL, TBB.
find_package(PCL 1.13 REQUIRED COMPONENTS common filters search kdtree features segmentation sample_consensus)
file(GLOB FCGRASP_FILTER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(filters ${FCGRASP_FILTER_SOURCES})
target_include_directories(filters PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(filters PUBLIC geometry io ${PCL_LIBRARIES} TBB::tbb)
target_include_directories(filters SYSTEM PUBLIC ${PCL_INCLUDE_DIRS})
fcgrasp_set_warnings(filters)

# Pipeline stages: each a Params struct, a contract and one const run(). PCL, Embree, Eigen, TBB.
find_package(PCL 1.13 REQUIRED COMPONENTS common io filters search kdtree features segmentation sample_consensus)
find_package(embree 3 REQUIRED)
file(GLOB FCGRASP_FILTER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(filters ${FCGRASP_FILTER_SOURCES})
target_include_directories(filters PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(filters PUBLIC grasp ${PCL_LIBRARIES} embree TBB::tbb)
target_include_directories(filters SYSTEM PUBLIC ${PCL_INCLUDE_DIRS})
fcgrasp_set_warnings(filters)

# The search, the exact force-closure test and grasp quality. Depends on Eigen, TBB and qhull only.
add_library(grasp
    search.cpp
    traversal.cpp
    spanning.cpp
    enumeration.cpp
    certificate.cpp
    force_closure.cpp
    wrenches.cpp
    quality.cpp
    epsilon.cpp
    concurrency.cpp
    refine.cpp
    random_baseline.cpp
    planner.cpp
    streaming_search.cpp
    ranking.cpp
    streaming.cpp
    set_bound.cpp
)
add_library(fcgrasp::grasp ALIAS grasp)
target_include_directories(grasp PUBLIC
    $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/fcgrasp>)
target_link_libraries(grasp PUBLIC Eigen3::Eigen PRIVATE TBB::tbb Qhull::qhull_r)
fcgrasp_set_warnings(grasp)

install(TARGETS grasp EXPORT fcgraspTargets
    ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
    LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/fcgrasp/grasp
    FILES_MATCHING PATTERN "*.hpp")

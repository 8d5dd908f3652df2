# A real hand from its URDF (issue 27): kinematics, collision and the grasp placement solver.
# Depends on grasp (HandPlacement, InputError), Eigen, TBB and urdfdom (Debian liburdfdom-dev).
find_package(urdfdom REQUIRED)
find_package(nlohmann_json 3 REQUIRED)

add_library(hand
    hand_model.cpp
    obstacles.cpp
    solver.cpp
    shipped.cpp
    hand_params.cpp
    hand_view.cpp
)
add_library(fcgrasp::hand ALIAS hand)
target_include_directories(hand PUBLIC
    $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}/fcgrasp>)
target_include_directories(hand PRIVATE ${urdfdom_INCLUDE_DIRS})
target_link_libraries(hand PUBLIC grasp Eigen3::Eigen nlohmann_json::nlohmann_json PRIVATE geometry TBB::tbb urdfdom::urdfdom_model)
target_compile_definitions(hand PRIVATE
    FCGRASP_HAND_SOURCE_DIR="${PROJECT_SOURCE_DIR}/data/hands"
    FCGRASP_HAND_INSTALL_DIR="${CMAKE_INSTALL_FULL_DATADIR}/fcgrasp/hands")
fcgrasp_set_warnings(hand)

install(TARGETS hand
    ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR}
    LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR}/fcgrasp/hand
    FILES_MATCHING PATTERN "*.hpp")
install(DIRECTORY ${PROJECT_SOURCE_DIR}/data/hands DESTINATION ${CMAKE_INSTALL_DATADIR}/fcgrasp)

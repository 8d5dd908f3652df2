# The report of a grasps document: the picture (report.hpp: the document's checks, the view, the
# canvas with depth, the colours and the four panels) and its 3-D counterpart grasps.ply
# (grasps_ply.hpp). OpenCV, Eigen, nlohmann_json and io (the atomic file writer).
find_package(OpenCV 4 REQUIRED COMPONENTS core imgcodecs imgproc)
find_package(nlohmann_json 3 REQUIRED)
add_library(report
    grasps_document.cpp
    view.cpp
    canvas.cpp
    colours.cpp
    text.cpp
    scene.cpp
    panels.cpp
    grasp_panel.cpp
    report.cpp
    grasps_ply.cpp
    report_html.cpp
)
target_include_directories(report PUBLIC ${PROJECT_SOURCE_DIR})
target_include_directories(report SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
# grasp for InputError; io for the one atomic file writer.
target_link_libraries(report
    PUBLIC grasp opencv_core opencv_imgproc nlohmann_json::nlohmann_json
    PRIVATE opencv_imgcodecs io)
# report.html's viewer (viewer/): the build tree's bundle, else the installed one.
target_compile_definitions(report PRIVATE
    FCGRASP_VIEWER_BUILD_DIR="${FCGRASP_VIEWER_DIR}"
    FCGRASP_VIEWER_INSTALL_DIR="${CMAKE_INSTALL_FULL_DATADIR}/fcgrasp/viewer")
fcgrasp_set_warnings(report)

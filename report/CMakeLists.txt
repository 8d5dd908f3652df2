# The report picture of a grasps document (report.hpp): the document's checks, the view, the
# canvas with depth, the colours and the four panels. OpenCV, Eigen and nlohmann_json.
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
)
target_include_directories(report PUBLIC ${PROJECT_SOURCE_DIR})
target_include_directories(report SYSTEM PUBLIC ${OpenCV_INCLUDE_DIRS})
# grasp for InputError; atomic_file (pipeline/io, defined in pipeline/CMakeLists.txt) is the one
# atomic file writer, kept in its own target so report does not depend on the whole pipeline.
target_link_libraries(report
    PUBLIC grasp opencv_core opencv_imgproc nlohmann_json::nlohmann_json
    PRIVATE opencv_imgcodecs atomic_file)
fcgrasp_set_warnings(report)

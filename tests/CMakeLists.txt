find_package(GTest REQUIRED)
include(GoogleTest)

# Every tests/<folder>/test_*.cpp is one GoogleTest executable, run by ctest.
file(GLOB_RECURSE FCGRASP_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*/test_*.cpp)
foreach(source ${FCGRASP_TEST_SOURCES})
    get_filename_component(name ${source} NAME_WE)
    add_executable(${name} ${source})
    target_link_libraries(${name} PRIVATE grasp geometry io filters report pipeline apps GTest::gtest_main TBB::tbb)
    target_compile_definitions(${name} PRIVATE
        FCGRASP_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
        FCGRASP_BINARY="$<TARGET_FILE:fcgrasp>")
    fcgrasp_set_warnings(${name})
    # Each test carries its executable's name as a label (`ctest -L test_search`).
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 900 LABELS ${name})
endforeach()

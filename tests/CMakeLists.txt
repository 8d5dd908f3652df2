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
    # Each test carries its executable's name as a label (`ctest -L test_search`). The Ctrl-C
    # tests time the exit after SIGINT against a limit: they run alone (`ctest -j` would share
    # the cores with another test's search; a CI run once saw 2 s where an idle machine gives 1).
    set(serial FALSE)
    if(name STREQUAL "test_interrupt")
        set(serial TRUE)
    endif()
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60
                         PROPERTIES TIMEOUT 900 LABELS ${name} RUN_SERIAL ${serial})
endforeach()

# tests/python/test_*.py: the Python module's pytest suites, one ctest test each (when built).
if(TARGET _fcgrasp)
    file(GLOB FCGRASP_PY_TESTS CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/python/test_*.py)
    foreach(source ${FCGRASP_PY_TESTS})
        get_filename_component(name ${source} NAME_WE)
        add_test(NAME python_${name}
                 COMMAND ${FCGRASP_PYTHON_EXECUTABLE} -m pytest -q -p no:cacheprovider ${source})
        set(serial FALSE)
        if(name STREQUAL "test_interrupt")
            set(serial TRUE)
        endif()
        set_tests_properties(python_${name} PROPERTIES TIMEOUT 900 LABELS python RUN_SERIAL ${serial}
            ENVIRONMENT "PYTHONPATH=${CMAKE_BINARY_DIR}/python;FCGRASP_BIN=$<TARGET_FILE:fcgrasp>;FCGRASP_SOURCE=${PROJECT_SOURCE_DIR};MPLBACKEND=Agg;PYTHONDONTWRITEBYTECODE=1")
    endforeach()
endif()

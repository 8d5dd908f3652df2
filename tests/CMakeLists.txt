find_package(GTest REQUIRED)
include(GoogleTest)

# Every tests/<folder>/test_*.cpp is one GoogleTest executable, run by ctest.
file(GLOB_RECURSE FCGRASP_TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*/test_*.cpp)
foreach(source ${FCGRASP_TEST_SOURCES})
    get_filename_component(name ${source} NAME_WE)
    add_executable(${name} ${source})
    target_link_libraries(${name} PRIVATE grasp geometry hand io filters report pipeline apps GTest::gtest_main TBB::tbb)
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

# report.html in a real headless browser (tests/viewer/test_viewer.mjs, puppeteer-core against the
# system's chromium-headless-shell): pages of the duck without and with the Allegro hand, made by
# fcgrasp itself. Exit 77 (skipped) without a browser, except under CI=true, where that fails.
if(TARGET viewer_bundle)
    set(viewer_out ${CMAKE_BINARY_DIR}/viewer_test)
    add_test(NAME viewer_page_duck
             COMMAND $<TARGET_FILE:fcgrasp> run ${PROJECT_SOURCE_DIR}/samples/duck.yaml
                     -o ${viewer_out}/duck -q)
    set_tests_properties(viewer_page_duck PROPERTIES FIXTURES_SETUP viewer_duck LABELS viewer)
    add_test(NAME viewer_page_duck_hand
             COMMAND $<TARGET_FILE:fcgrasp> run ${PROJECT_SOURCE_DIR}/samples/duck.yaml
                     -o ${viewer_out}/duck_hand -q --hand allegro_right
                     --set grasp.output_grasps=10)
    set_tests_properties(viewer_page_duck_hand PROPERTIES FIXTURES_SETUP viewer_duck_hand
                         LABELS viewer TIMEOUT 900)
    foreach(page duck duck_hand)
        set(extra "")
        if(page STREQUAL "duck_hand")
            set(extra --expect-hand)
        endif()
        add_test(NAME viewer_report_html_${page}
                 COMMAND ${FCGRASP_NODE} ${PROJECT_SOURCE_DIR}/tests/viewer/test_viewer.mjs
                         --html ${viewer_out}/${page}/report.html
                         --out ${viewer_out}/screenshots_${page} ${extra})
        set_tests_properties(viewer_report_html_${page} PROPERTIES
            ENVIRONMENT "FCGRASP_NODE_MODULES=${FCGRASP_VIEWER_NODE_MODULES}"
            SKIP_RETURN_CODE 77 TIMEOUT 300 FIXTURES_REQUIRED viewer_${page} LABELS viewer)
    endforeach()
endif()

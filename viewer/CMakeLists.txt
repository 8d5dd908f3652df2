# report.html's viewer: src/*.js and three.js bundled by esbuild into one minified script, and the
# page's template; fcgrasp inlines both (and the run's payload) into each output folder's
# report.html. node_modules lives in the build tree (npm ci from the committed lockfile).
find_program(FCGRASP_NPM npm REQUIRED)
find_program(FCGRASP_NODE node REQUIRED)

set(FCGRASP_VIEWER_DIR ${CMAKE_BINARY_DIR}/viewer CACHE INTERNAL "build folder of the report viewer")
set(FCGRASP_VIEWER_BUNDLE ${FCGRASP_VIEWER_DIR}/fcgrasp_viewer.js CACHE INTERNAL "report viewer script")
set(FCGRASP_VIEWER_TEMPLATE ${FCGRASP_VIEWER_DIR}/report_template.html CACHE INTERNAL "report page template")
set(FCGRASP_VIEWER_NODE_MODULES ${FCGRASP_VIEWER_DIR}/node_modules CACHE INTERNAL "the viewer's node_modules")

file(MAKE_DIRECTORY ${FCGRASP_VIEWER_DIR})
file(GLOB FCGRASP_VIEWER_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.js)
set(stamp ${FCGRASP_VIEWER_DIR}/npm-ci.stamp)

# npm ci again only when the lockfile (or package.json) changes.
add_custom_command(
    OUTPUT ${stamp}
    COMMAND ${CMAKE_COMMAND} -E copy_if_different ${CMAKE_CURRENT_SOURCE_DIR}/package.json
            ${CMAKE_CURRENT_SOURCE_DIR}/package-lock.json ${FCGRASP_VIEWER_DIR}
    COMMAND ${FCGRASP_NPM} ci --no-audit --no-fund --include=dev --loglevel=error
    COMMAND ${CMAKE_COMMAND} -E touch ${stamp}
    WORKING_DIRECTORY ${FCGRASP_VIEWER_DIR}
    DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/package.json ${CMAKE_CURRENT_SOURCE_DIR}/package-lock.json
    COMMENT "viewer: npm ci (three, esbuild, puppeteer-core) in ${FCGRASP_VIEWER_DIR}"
    VERBATIM)

add_custom_command(
    OUTPUT ${FCGRASP_VIEWER_BUNDLE} ${FCGRASP_VIEWER_TEMPLATE}
    COMMAND ${CMAKE_COMMAND} -E env FCGRASP_NODE_MODULES=${FCGRASP_VIEWER_NODE_MODULES}
            ${FCGRASP_NODE} ${CMAKE_CURRENT_SOURCE_DIR}/build.mjs ${FCGRASP_VIEWER_DIR}
    WORKING_DIRECTORY ${FCGRASP_VIEWER_DIR}
    DEPENDS ${stamp} ${FCGRASP_VIEWER_SOURCES} ${CMAKE_CURRENT_SOURCE_DIR}/template.html
            ${CMAKE_CURRENT_SOURCE_DIR}/build.mjs ${CMAKE_CURRENT_SOURCE_DIR}/package-lock.json
    COMMENT "viewer: esbuild bundle and report template"
    VERBATIM)

add_custom_target(viewer_bundle ALL DEPENDS ${FCGRASP_VIEWER_BUNDLE} ${FCGRASP_VIEWER_TEMPLATE})

install(FILES ${FCGRASP_VIEWER_BUNDLE} ${FCGRASP_VIEWER_TEMPLATE} ${FCGRASP_VIEWER_NODE_MODULES}/three/LICENSE
        DESTINATION ${CMAKE_INSTALL_DATADIR}/fcgrasp/viewer)

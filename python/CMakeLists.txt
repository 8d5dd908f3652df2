# The Python module `fcgrasp` (pybind11): build/python/fcgrasp/ holds the package, so
# `PYTHONPATH=build/python python3 -c "import fcgrasp"` works from the build tree, and
# `make python` installs it (cmake --install --component python).
# Debian's interpreter, which has python3-numpy (a pyenv or venv python3 earlier on PATH may not).
if(NOT DEFINED Python_EXECUTABLE AND EXISTS /usr/bin/python3)
    set(Python_EXECUTABLE /usr/bin/python3 CACHE FILEPATH "the Python the module is built for")
endif()
set(PYBIND11_FINDPYTHON ON)
find_package(Python 3.7 COMPONENTS Interpreter Development.Module QUIET)
if(Python_FOUND)
    find_package(pybind11 2.6 CONFIG QUIET)
endif()
if(NOT Python_FOUND OR NOT pybind11_FOUND)
    message(STATUS "fcgrasp: pybind11 or Python's headers not found (apt-get install pybind11-dev "
                   "python3-dev): "
                   "the Python module is not built")
    return()
endif()

set(FCGRASP_PYTHON_DIR ${CMAKE_BINARY_DIR}/python/fcgrasp)
# NO_EXTRAS: no link-time optimisation (the libraries are not built with it either).
pybind11_add_module(_fcgrasp MODULE NO_EXTRAS module.cpp arrays.cpp)
target_link_libraries(_fcgrasp PRIVATE apps pipeline)
set_target_properties(_fcgrasp PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${FCGRASP_PYTHON_DIR})
fcgrasp_set_warnings(_fcgrasp)

# The pure-Python part and the typing stub, copied next to the extension whenever they change.
set(FCGRASP_PY_FILES fcgrasp/__init__.py fcgrasp/__init__.pyi fcgrasp/py.typed)
set(copied)
foreach(f ${FCGRASP_PY_FILES})
    get_filename_component(name ${f} NAME)
    add_custom_command(OUTPUT ${FCGRASP_PYTHON_DIR}/${name}
        COMMAND ${CMAKE_COMMAND} -E copy ${CMAKE_CURRENT_SOURCE_DIR}/${f} ${FCGRASP_PYTHON_DIR}/${name}
        DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${f})
    list(APPEND copied ${FCGRASP_PYTHON_DIR}/${name})
endforeach()
add_custom_target(fcgrasp_python_files ALL DEPENDS ${copied})
add_dependencies(_fcgrasp fcgrasp_python_files viewer_bundle)

set(FCGRASP_PYTHON_INSTALL_DIR
    "/usr/local/lib/python${Python_VERSION_MAJOR}.${Python_VERSION_MINOR}/dist-packages" CACHE PATH
    "where `make python` installs the fcgrasp package")
install(TARGETS _fcgrasp LIBRARY DESTINATION ${FCGRASP_PYTHON_INSTALL_DIR}/fcgrasp
        COMPONENT python EXCLUDE_FROM_ALL)
install(FILES ${FCGRASP_PY_FILES} DESTINATION ${FCGRASP_PYTHON_INSTALL_DIR}/fcgrasp
        COMPONENT python EXCLUDE_FROM_ALL)
set(FCGRASP_PYTHON_EXECUTABLE ${Python_EXECUTABLE} PARENT_SCOPE)

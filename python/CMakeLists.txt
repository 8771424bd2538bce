# The Python module `dangerfield` (pybind11 from Debian, the system
# interpreter /usr/bin/python3 and its numpy): build/python/dangerfield is
# importable as it is (PYTHONPATH=build/python); `cmake --install` puts the
# package into DANGERFIELD_PYTHON_INSTALL_DIR.
set(PYBIND11_FINDPYTHON ON)
if(NOT DEFINED Python_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python_EXECUTABLE /usr/bin/python3)
endif()
find_package(pybind11 2.10 CONFIG REQUIRED)

pybind11_add_module(dangerfield_python MODULE
  src/module.cpp src/common.cpp src/bind_robot.cpp src/bind_obstacles.cpp src/bind_field.cpp
  src/bind_control.cpp src/bind_sim.cpp)
set(DANGERFIELD_PYTHON_PACKAGE ${CMAKE_BINARY_DIR}/python/dangerfield)
set_target_properties(dangerfield_python PROPERTIES OUTPUT_NAME _dangerfield
  LIBRARY_OUTPUT_DIRECTORY ${DANGERFIELD_PYTHON_PACKAGE})
target_include_directories(dangerfield_python PRIVATE ${PROJECT_SOURCE_DIR}/src)
target_link_libraries(dangerfield_python PRIVATE dangerfield::sim dangerfield_warnings)

set(DANGERFIELD_PYTHON_INSTALL_DIR
  ${CMAKE_INSTALL_LIBDIR}/python${Python_VERSION_MAJOR}.${Python_VERSION_MINOR}/dist-packages
  CACHE STRING "Where the Python package is installed, relative to the prefix")
if(IS_ABSOLUTE "${DANGERFIELD_PYTHON_INSTALL_DIR}")
  message(FATAL_ERROR "DANGERFIELD_PYTHON_INSTALL_DIR: expected a path relative to the prefix")
endif()

# The package's Python files, and where each copy finds the data: the
# source tree for the build tree's, the install's (relative) for the installed one.
set(DANGERFIELD_PYTHON_DATA_DIR ${PROJECT_SOURCE_DIR})
configure_file(dangerfield/_config.py.in ${DANGERFIELD_PYTHON_PACKAGE}/_config.py @ONLY)
file(RELATIVE_PATH DANGERFIELD_PYTHON_DATA_DIR
  ${CMAKE_INSTALL_PREFIX}/${DANGERFIELD_PYTHON_INSTALL_DIR}/dangerfield
  ${CMAKE_INSTALL_PREFIX}/${CMAKE_INSTALL_DATADIR}/dangerfield)
configure_file(dangerfield/_config.py.in ${CMAKE_BINARY_DIR}/python_install/_config.py @ONLY)
configure_file(dangerfield/__init__.py ${DANGERFIELD_PYTHON_PACKAGE}/__init__.py COPYONLY)
# The type stubs (scripts/make_python_stubs.py writes them) and PEP 561's marker.
configure_file(dangerfield/_dangerfield.pyi ${DANGERFIELD_PYTHON_PACKAGE}/_dangerfield.pyi COPYONLY)
configure_file(dangerfield/py.typed ${DANGERFIELD_PYTHON_PACKAGE}/py.typed COPYONLY)

install(TARGETS dangerfield_python LIBRARY DESTINATION ${DANGERFIELD_PYTHON_INSTALL_DIR}/dangerfield)
install(FILES dangerfield/__init__.py ${CMAKE_BINARY_DIR}/python_install/_config.py
  dangerfield/_dangerfield.pyi dangerfield/py.typed
  DESTINATION ${DANGERFIELD_PYTHON_INSTALL_DIR}/dangerfield)

# The tests (pytest, one CTest test per file) and the examples, on the build
# tree's package and CLI.
if(DANGERFIELD_BUILD_TESTS)
  set(env PYTHONPATH=${CMAKE_BINARY_DIR}/python DANGERFIELD_CLI=$<TARGET_FILE:dangerfield>
      DANGERFIELD_SOURCE_DIR=${PROJECT_SOURCE_DIR} MPLBACKEND=Agg PYTHONDONTWRITEBYTECODE=1
      DANGERFIELD_PIP_BUILD_DIR=${CMAKE_BINARY_DIR}/pip)
  file(GLOB tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/tests/test_*.py)
  foreach(t ${tests})
    get_filename_component(name ${t} NAME_WE)
    add_test(NAME python_${name}
      COMMAND ${Python_EXECUTABLE} -m pytest -q -p no:cacheprovider ${t}
      WORKING_DIRECTORY ${CMAKE_CURRENT_SOURCE_DIR}/tests)
    set_tests_properties(python_${name} PROPERTIES ENVIRONMENT "${env}")
  endforeach()
  foreach(example field_around_person gain_sweep step_and_plot)
    set(args --out ${CMAKE_BINARY_DIR}/examples_python)
    if(example STREQUAL gain_sweep OR example STREQUAL step_and_plot)
      list(APPEND args --scenario ${PROJECT_SOURCE_DIR}/tests/data/scenarios/machine_tending_short.yaml)
    endif()
    if(example STREQUAL step_and_plot)
      list(APPEND args --seconds 10 --every 5)
    endif()
    add_test(NAME example_python_${example}
      COMMAND ${Python_EXECUTABLE} ${PROJECT_SOURCE_DIR}/examples/python/${example}.py ${args})
    set_tests_properties(example_python_${example} PROPERTIES ENVIRONMENT "${env}")
  endforeach()
endif()

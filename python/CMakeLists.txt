# The Python package `vmfer` (docs/python.md): a pybind11 module over the
# host's core library, and the Python layer that gives it its public names.
# Built when a Python interpreter with NumPy, its headers and pybind11 are
# found (python3-dev, python3-numpy, pybind11-dev on Debian); the
# interpreter is CMake's Python_EXECUTABLE. In the build tree the package
# is <build>/python/vmfer, so PYTHONPATH=<build>/python imports it;
# installed, it goes to <prefix>/${VMFER_PYTHON_INSTALL_DIR}/vmfer.
if(VMFER_SANITIZE OR VMFER_FUZZ)
  # python3 itself is not built with the sanitizers' runtimes, which must be
  # loaded first.
  message(STATUS "Python package skipped in sanitizer and fuzzing builds")
  return()
endif()
find_package(Python 3.8 COMPONENTS Interpreter Development.Module)
if(NOT Python_FOUND)
  message(STATUS "Python package skipped: no Python 3 interpreter with its "
                 "headers (python3-dev); set Python_EXECUTABLE to choose one")
  return()
endif()
execute_process(COMMAND "${Python_EXECUTABLE}" -c "import numpy"
                RESULT_VARIABLE numpy_missing OUTPUT_QUIET ERROR_QUIET)
if(numpy_missing)
  message(STATUS "Python package skipped: ${Python_EXECUTABLE} has no NumPy "
                 "(python3-numpy); set Python_EXECUTABLE to one that has")
  return()
endif()
find_package(pybind11 2.6 CONFIG QUIET)
if(NOT pybind11_FOUND)
  message(STATUS "Python package skipped: pybind11 not found (pybind11-dev)")
  return()
endif()
message(STATUS "Python package: built for ${Python_EXECUTABLE} "
               "(Python ${Python_VERSION}, pybind11 ${pybind11_VERSION})")

set(VMFER_PYTHON_INSTALL_DIR "lib/python3/dist-packages" CACHE STRING
    "Where `cmake --install` puts the package, under the prefix (Debian's layout)")
set(package_dir "${PROJECT_BINARY_DIR}/python/vmfer")

pybind11_add_module(_vmfer MODULE NO_EXTRAS
  src/module.cpp
  src/arrays.cpp
  src/plugins.cpp
  src/stream.cpp
  src/feedback.cpp
  src/sampler.cpp
  src/replay.cpp)
target_include_directories(_vmfer PRIVATE "${PROJECT_SOURCE_DIR}/host")
# The static core stays inside the module: none of its symbols (TOML++'s,
# the loader's) is exported to other extension modules.
target_link_libraries(_vmfer PRIVATE vmfer_host_core)
target_link_options(_vmfer PRIVATE "LINKER:--exclude-libs,ALL")

# The plugins' folder relative to the package folder, in the build tree and
# installed; the module takes the first that exists (src/plugins.cpp).
file(RELATIVE_PATH build_rel "${package_dir}" "${VMFER_PLUGIN_OUTPUT_DIR}")
file(RELATIVE_PATH install_rel "/prefix/${VMFER_PYTHON_INSTALL_DIR}/vmfer"
     "/prefix/${VMFER_PLUGIN_SUBDIR}")
target_compile_definitions(_vmfer PRIVATE
  VMFER_PY_BUILD_PLUGINS="${build_rel}"
  VMFER_PY_INSTALL_PLUGINS="${install_rel}")
set_target_properties(_vmfer PROPERTIES LIBRARY_OUTPUT_DIRECTORY "${package_dir}")
# Importing the package loads the plugins: build them with it.
add_dependencies(_vmfer uniform per vmf)

set(sources vmfer/__init__.py vmfer/_sampler.py vmfer/_replay.py)
foreach(f ${sources})
  configure_file(${f} "${PROJECT_BINARY_DIR}/python/${f}" COPYONLY)
endforeach()

install(TARGETS _vmfer LIBRARY DESTINATION "${VMFER_PYTHON_INSTALL_DIR}/vmfer")
install(FILES ${sources} DESTINATION "${VMFER_PYTHON_INSTALL_DIR}/vmfer")

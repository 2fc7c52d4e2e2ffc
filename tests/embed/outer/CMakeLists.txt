# A project that holds vmfer as a subproject (tests/embed/embed_test.sh):
# vmfer's host and plugins, without its tests and benchmarks, and a plugin
# of the project's own built with vmfer's vmfer_add_plugin().
#   cmake -S outer -B build -DVMFER_SOURCE=<vmfer tree> -DVMFER_PLUGIN_SOURCE=<plugin.cpp>
cmake_minimum_required(VERSION 3.25)
project(vmfer-embedded LANGUAGES C CXX)
set(VMFER_SOURCE "" CACHE PATH "the vmfer source tree")
set(VMFER_PLUGIN_SOURCE "" CACHE FILEPATH "the source file of the project's own plugin")

# The options of the tree, as normal variables (policy CMP0077). MPI and
# the Python package are left out: finding them costs the configure step
# more time than the build of what the test runs.
set(VMFER_BUILD_TESTS OFF)
set(VMFER_BUILD_BENCH OFF)
set(VMFER_WITH_MPI OFF)
set(VMFER_PYTHON OFF)
add_subdirectory("${VMFER_SOURCE}" vmfer)

# Written to this project's build folder, installed where vmfer's host looks.
vmfer_add_plugin(embedded SOURCES "${VMFER_PLUGIN_SOURCE}")

# The host program `vmfer`. It depends on abi/ only: never on a plugin and
# never on the SDK.
#
# One folder and one static library per part. Includes name the part
# ("core/loader.hpp"), and each part compiles against a view of the tree
# that holds only itself and the parts it may use, so that an include in the
# wrong direction fails to compile:
#
#   core/    loading, instances, parameters, configuration, run folders,
#            the checkpoint file format           <- abi/ only
#   train/   `vmfer train`: the stages, checkpoint contents, resume  <- core
#   check/   `vmfer check`: the conformance suite                    <- core
#   report/  `vmfer report`: runs, statistics, tables, SVG           <- core
#   sweep/   `vmfer sweep`: the sweep file, local pool, MPI          <- core
#   render/  `vmfer render`: episodes to an animated WebP            <- core
#   main.cpp the command line; one entry point per command           <- all
set(VMFER_DEFAULT_CONFIG_FILE "${PROJECT_SOURCE_DIR}/configs/default.toml")
file(READ "${VMFER_DEFAULT_CONFIG_FILE}" VMFER_DEFAULT_CONFIG_TEXT)
configure_file(core/default_config.cpp.in "${CMAKE_CURRENT_BINARY_DIR}/default_config.cpp" @ONLY)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS "${VMFER_DEFAULT_CONFIG_FILE}")

# vmfer_host_part(NAME SOURCES ... [USES part ...])
# The library vmfer_host_NAME from host/NAME/. It sees host/NAME and the
# folders of USES (through links in the build tree), nothing else of host/.
function(vmfer_host_part name)
  cmake_parse_arguments(ARG "" "" "SOURCES;USES" ${ARGN})
  add_library(vmfer_host_${name} STATIC ${ARG_SOURCES})
  set(view "${CMAKE_CURRENT_BINARY_DIR}/view/${name}")
  file(MAKE_DIRECTORY "${view}")
  foreach(part ${name} ${ARG_USES})
    file(CREATE_LINK "${CMAKE_CURRENT_SOURCE_DIR}/${part}" "${view}/${part}" SYMBOLIC)
  endforeach()
  target_include_directories(vmfer_host_${name} PRIVATE "${view}")
  foreach(part ${ARG_USES})
    target_link_libraries(vmfer_host_${name} PUBLIC vmfer_host_${part})
  endforeach()
endfunction()

# The core reads what comes from outside (the TOML configuration and its
# --set overrides, plugin libraries and their descriptors and schemas,
# checkpoint files); the fuzz targets link it alone.
vmfer_host_part(core SOURCES
  core/loader.cpp
  core/probe.cpp
  core/catalog.cpp
  core/params.cpp
  core/config.cpp
  core/instances.cpp
  core/services.cpp
  core/seeds.cpp
  core/guard.cpp
  core/checkpoint.cpp
  core/run_files.cpp
  "${CMAKE_CURRENT_BINARY_DIR}/default_config.cpp")
find_package(ZLIB REQUIRED)  # crc32 of checkpoints
target_link_libraries(vmfer_host_core PUBLIC vmfer::abi tomlplusplus::tomlplusplus
                      ZLIB::ZLIB ${CMAKE_DL_LIBS} Threads::Threads)
target_compile_definitions(vmfer_host_core PUBLIC
  VMFER_PLUGIN_SUBDIR="${VMFER_PLUGIN_SUBDIR}"
  VMFER_VERSION="${PROJECT_VERSION}")

vmfer_host_part(train USES core SOURCES
  train/command.cpp
  train/replay.cpp
  train/her.cpp
  train/run.cpp
  train/collect.cpp
  train/learn.cpp
  train/evaluate.cpp
  train/record.cpp
  train/trainer.cpp)

vmfer_host_part(check USES core SOURCES
  check/check.cpp
  check/output.cpp
  check/child.cpp
  check/suite.cpp
  check/memory.cpp
  check/host_runner.cpp
  check/training.cpp
  check/env.cpp
  check/env_render.cpp
  check/env_bad_calls.cpp
  check/algorithm.cpp
  check/algorithm_gradients.cpp
  check/algorithm_feedback.cpp
  check/algorithm_bad_calls.cpp
  check/sampler.cpp
  check/sampler_feedback.cpp
  check/sampler_bad_calls.cpp)

vmfer_host_part(report USES core SOURCES
  report/robust.cpp
  report/aggregate.cpp
  report/report.cpp
  report/runs.cpp
  report/csv.cpp
  report/groups.cpp
  report/statistics.cpp
  report/tables.cpp
  report/figures.cpp
  report/svg.cpp
  report/format.cpp)

vmfer_host_part(sweep USES core SOURCES
  sweep/sweep.cpp
  sweep/file.cpp
  sweep/run_folder.cpp
  sweep/plan.cpp
  sweep/scheduler.cpp
  sweep/children.cpp
  sweep/progress.cpp
  sweep/summary.cpp
  sweep/launcher.cpp)
# `vmfer sweep` under mpirun/srun (VMFER_HAVE_MPI, top-level CMakeLists.txt).
# Linking MPI initialises nothing: only a sweep started by a launcher calls
# MPI_Init.
if(VMFER_HAVE_MPI)
  target_sources(vmfer_host_sweep PRIVATE sweep/mpi.cpp)
  target_link_libraries(vmfer_host_sweep PRIVATE MPI::MPI_CXX)
  target_compile_definitions(vmfer_host_sweep PRIVATE VMFER_HAVE_MPI=1)
endif()

vmfer_host_part(render USES core SOURCES
  render/render.cpp
  render/animation.cpp)
# libwebp (libwebpmux: WebPAnimEncoder) encodes `vmfer render`'s animations.
find_package(PkgConfig REQUIRED)
pkg_check_modules(WEBPMUX REQUIRED IMPORTED_TARGET libwebpmux libwebp)
target_link_libraries(vmfer_host_render PRIVATE PkgConfig::WEBPMUX)

# Every part, and the view of the whole host/ that main.cpp and the tests
# include from.
add_library(vmfer_host INTERFACE)
target_link_libraries(vmfer_host INTERFACE vmfer_host_train vmfer_host_check
                      vmfer_host_report vmfer_host_sweep vmfer_host_render)
target_include_directories(vmfer_host INTERFACE "${CMAKE_CURRENT_SOURCE_DIR}")

add_executable(vmfer main.cpp)
target_link_libraries(vmfer PRIVATE vmfer_host CLI11::CLI11)
install(TARGETS vmfer RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

# The host program `vmfer`. It depends on abi/ only: never on a plugin and
# never on the SDK.
set(VMFER_DEFAULT_CONFIG_FILE "${CMAKE_SOURCE_DIR}/configs/default.toml")
file(READ "${VMFER_DEFAULT_CONFIG_FILE}" VMFER_DEFAULT_CONFIG_TEXT)
configure_file(default_config.cpp.in "${CMAKE_CURRENT_BINARY_DIR}/default_config.cpp" @ONLY)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS "${VMFER_DEFAULT_CONFIG_FILE}")

# Two layers. vmfer_host_config reads what comes from outside (the TOML
# configuration and its --set overrides, plugin libraries and their
# descriptors and schemas, checkpoint files); the fuzz targets link it alone.
# vmfer_host adds everything that runs: training, check, report, sweep and
# render.
add_library(vmfer_host_config STATIC
  loader.cpp
  params.cpp
  config.cpp
  instances.cpp
  seeds.cpp
  guard.cpp
  checkpoint.cpp
  "${CMAKE_CURRENT_BINARY_DIR}/default_config.cpp")
target_include_directories(vmfer_host_config PUBLIC "${CMAKE_CURRENT_SOURCE_DIR}")
find_package(ZLIB REQUIRED)  # crc32 of checkpoints
target_link_libraries(vmfer_host_config PUBLIC vmfer::abi tomlplusplus::tomlplusplus
                      ZLIB::ZLIB ${CMAKE_DL_LIBS} Threads::Threads)
target_compile_definitions(vmfer_host_config PUBLIC
  VMFER_PLUGIN_SUBDIR="${VMFER_PLUGIN_SUBDIR}"
  VMFER_VERSION="${PROJECT_VERSION}")

add_library(vmfer_host STATIC
  replay.cpp
  run_files.cpp
  run.cpp
  collect.cpp
  learn.cpp
  evaluate.cpp
  record.cpp
  trainer.cpp
  her.cpp
  check.cpp
  report.cpp
  report_runs.cpp
  report_svg.cpp
  sweep.cpp
  sweep_file.cpp
  sweep_exec.cpp
  render.cpp
  animation.cpp)
# libwebp (libwebpmux: WebPAnimEncoder) encodes `vmfer render`'s animations.
find_package(PkgConfig REQUIRED)
pkg_check_modules(WEBPMUX REQUIRED IMPORTED_TARGET libwebpmux libwebp)
target_link_libraries(vmfer_host PUBLIC vmfer_host_config PRIVATE PkgConfig::WEBPMUX)

# `vmfer sweep` under mpirun/srun (VMFER_HAVE_MPI, top-level CMakeLists.txt).
# Linking MPI initialises nothing: only a sweep started by a launcher calls
# MPI_Init.
if(VMFER_HAVE_MPI)
  target_sources(vmfer_host PRIVATE sweep_mpi.cpp)
  target_link_libraries(vmfer_host PRIVATE MPI::MPI_CXX)
  target_compile_definitions(vmfer_host PRIVATE VMFER_HAVE_MPI=1)
endif()

add_executable(vmfer main.cpp)
target_link_libraries(vmfer PRIVATE vmfer_host CLI11::CLI11)
install(TARGETS vmfer RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})

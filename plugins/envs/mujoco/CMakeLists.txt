# MuJoCo environments: hopper, walker2d, halfcheetah, ant, swimmer, humanoid
# and reach. The project's MJCF models are copied beside the library (build
# tree and install tree), where the plugin looks for them.
# (The target is not called "mujoco": Debian's mujocoConfig.cmake skips defining
# mujoco::mujoco when a target named "mujoco" exists.)
if(NOT VMFER_WITH_MUJOCO)
  return()
endif()
find_package(mujoco REQUIRED)

# Rendering (renderer.cpp) opens libOSMesa with dlopen on the first frame:
# no OpenGL library is linked, and none is needed to build.
vmfer_add_plugin(mujoco-envs SOURCES plugin.cpp renderer.cpp
                 LIBRARIES mujoco::mujoco ${CMAKE_DL_LIBS})

# One model per task (locomotion.hpp, reach.hpp: the file each task reads).
set(vmfer_mujoco_model_copies)
foreach(task ant halfcheetah hopper humanoid reach swimmer walker2d)
  set(name "${task}.xml")
  set(model "${CMAKE_CURRENT_SOURCE_DIR}/models/${name}")
  set(copy "${VMFER_PLUGIN_OUTPUT_DIR}/mujoco-models/${name}")
  add_custom_command(OUTPUT "${copy}"
    COMMAND ${CMAKE_COMMAND} -E copy_if_different "${model}" "${copy}"
    DEPENDS "${model}" COMMENT "Copying MuJoCo model ${name}")
  list(APPEND vmfer_mujoco_model_copies "${copy}")
endforeach()
add_custom_target(mujoco-models DEPENDS ${vmfer_mujoco_model_copies})
add_dependencies(mujoco-envs mujoco-models)
install(DIRECTORY models/ DESTINATION ${VMFER_PLUGIN_SUBDIR}/mujoco-models
        FILES_MATCHING PATTERN "*.xml")

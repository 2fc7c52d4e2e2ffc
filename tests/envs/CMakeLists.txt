# Environment tests: the MJCF models against the reference facts, the MuJoCo
# tasks, reach and shooting through the built libraries' C tables.
if(VMFER_WITH_MUJOCO)
  find_package(mujoco REQUIRED)
  vmfer_add_test(test_env_models SOURCES test_models.cpp
                 LIBRARIES mujoco::mujoco NEEDS_PLUGINS mujoco-envs)
endif()
# The reference values are the generator's output from the fact sheet.
find_package(Python3 REQUIRED COMPONENTS Interpreter)
add_test(NAME env_model_reference_is_generated
         COMMAND Python3::Interpreter "${CMAKE_CURRENT_SOURCE_DIR}/gen_model_reference.py"
                 "${CMAKE_CURRENT_SOURCE_DIR}/model-facts.md" --check
                 "${CMAKE_CURRENT_SOURCE_DIR}/model_reference.inc")
if(VMFER_WITH_MUJOCO)
  vmfer_add_test(test_mujoco_envs SOURCES test_mujoco_envs.cpp
                 LIBRARIES ${CMAKE_DL_LIBS} NEEDS_PLUGINS mujoco-envs)
endif()
vmfer_add_test(test_shooting SOURCES test_shooting.cpp
               LIBRARIES ${CMAKE_DL_LIBS} NEEDS_PLUGINS shooting)
if(VMFER_WITH_MUJOCO)
  vmfer_add_test(test_reach SOURCES test_reach.cpp
                 LIBRARIES ${CMAKE_DL_LIBS} NEEDS_PLUGINS mujoco-envs)
endif()
if(VMFER_WITH_MUJOCO)
  vmfer_add_test(test_render SOURCES test_render.cpp
                 LIBRARIES ${CMAKE_DL_LIBS} NEEDS_PLUGINS mujoco-envs)
endif()

add_test(NAME install_tree_is_self_contained
         COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/install_test.sh" "${PROJECT_BINARY_DIR}")
# The CMake package of the install tree, and the examples/ projects built
# against it alone.
add_test(NAME install_package_builds_examples
         COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/package_test.sh" "${PROJECT_BINARY_DIR}"
                 "${PROJECT_SOURCE_DIR}" "${CMAKE_CXX_COMPILER}" "${CMAKE_C_COMPILER}")
# The SDK's promise (docs/abi.md): the plugins written against the 1.0 SDK
# (tests/sdk/frozen-1.0, never edited) built against the package of today.
add_test(NAME install_package_builds_sdk_frozen_1_0
         COMMAND bash "${CMAKE_CURRENT_SOURCE_DIR}/sdk_frozen_test.sh" "${PROJECT_BINARY_DIR}"
                 "${PROJECT_SOURCE_DIR}/tests/sdk/frozen-1.0" "${CMAKE_CXX_COMPILER}"
                 "${CMAKE_C_COMPILER}")
# All three write the build tree's install_manifest.txt.
set_tests_properties(install_tree_is_self_contained install_package_builds_examples
                     install_package_builds_sdk_frozen_1_0
                     PROPERTIES RESOURCE_LOCK vmfer_install)
# Building the examples checks the package, not the host's memory safety:
# the sanitizer pass of scripts/test.sh leaves them out (label "package").
set_tests_properties(install_package_builds_examples install_package_builds_sdk_frozen_1_0
                     PROPERTIES LABELS package)

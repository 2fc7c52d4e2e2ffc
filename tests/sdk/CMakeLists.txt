# The SDK's C glue in-process: how it answers extension ids.
vmfer_add_test(sdk_extension_test SOURCES extension_test.cpp)

vmfer_add_plugin(td3 SOURCES td3_plugin.cpp LIBRARIES vmfer::nn)

vmfer_add_plugin(redq SOURCES redq_plugin.cpp LIBRARIES vmfer::nn)

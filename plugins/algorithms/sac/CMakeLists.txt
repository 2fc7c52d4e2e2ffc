vmfer_add_plugin(sac SOURCES sac_plugin.cpp LIBRARIES vmfer::nn)

vmfer_add_test(nn_test SOURCES nn_test.cpp second_unit_test.cpp LIBRARIES vmfer::nn)

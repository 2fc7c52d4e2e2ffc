# The core: parameters, configuration, seeds, instances, the guard.
vmfer_add_test(host_unit_test SOURCES host_unit_test.cpp run_folder_test.cpp
  LIBRARIES vmfer_host)

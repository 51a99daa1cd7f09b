# DDS tests: each vendor in one process, Fast DDS <-> Cyclone DDS interop, and two-process
# exchanges (the test binary spawns itself as the reader). Every test uses its own domain ids
# (40..63) and a run name with the pid, so ctest -j can run them side by side.
tdaher_add_test(dds_test FAST_DDS
  SOURCES dds_test.cc interop_test.cc process_test.cc options_test.cc
  LIBS tdaher::dds)

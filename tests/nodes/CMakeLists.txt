# Node tests: the replay node over DDS in one process (domain 100), and the distributed
# `tdaher train` end to end with an actor killed mid-run (domain 101). The Fast DDS /dev/shm
# cleanup helper is the DDS tests' own.
tdaher_add_test(nodes_test SOURCES replay_node_test.cc distributed_train_test.cc
  LIBS tdaher::nodes)
target_include_directories(nodes_test PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../dds)
add_dependencies(nodes_test tdaher)
target_compile_definitions(nodes_test PRIVATE TDAHER_BINARY="$<TARGET_FILE:tdaher>"
  TDAHER_CONFIG_DIR="${PROJECT_SOURCE_DIR}/config")

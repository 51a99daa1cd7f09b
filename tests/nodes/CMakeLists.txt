# Node tests: the replay node over DDS in one process (domain 100), the actor node refusing bad
# weights (domain 116), the distributed
# `tdaher train` end to end with an actor killed mid-run (domain 101), and the monitor in one
# process and on running trains (domains 110-112). The Fast DDS /dev/shm cleanup helper is the
# DDS tests' own.
tdaher_add_test(nodes_test FAST_DDS SOURCES sender_binding_test.cc loop_watchdog_test.cc replay_node_test.cc actor_node_test.cc distributed_train_test.cc monitor_test.cc
  LIBS tdaher::nodes nlohmann_json::nlohmann_json)
target_include_directories(nodes_test PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../dds)
add_dependencies(nodes_test tdaher)
target_compile_definitions(nodes_test PRIVATE TDAHER_BINARY="$<TARGET_FILE:tdaher>"
  TDAHER_CONFIG_DIR="${PROJECT_SOURCE_DIR}/config")

# The tdaher binary's distributed runs end to end: lockstep over DDS = --inproc (domains 102, 103),
# Cyclone actors with a Fast DDS replay and learner (domain 105).
tdaher_add_test(dds_train_test FAST_DDS SOURCES dds_train_test.cc LIBS tdaher::dds)
target_include_directories(dds_train_test PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../dds)
add_dependencies(dds_train_test tdaher)
target_compile_definitions(dds_train_test PRIVATE TDAHER_BINARY="$<TARGET_FILE:tdaher>"
  TDAHER_CONFIG_DIR="${PROJECT_SOURCE_DIR}/config")

# Outsiders written with the vendors' own APIs against the IDL attack a run (outsider_test.cc;
# domains 124, 125).
tdaher_add_test(outsider_test FAST_DDS SOURCES outsider_test.cc LIBS tdaher::idl_fastdds tdaher::idl_cyclone tdaher::dds tdaher::experiment)
target_include_directories(outsider_test PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../dds)
add_dependencies(outsider_test tdaher)
target_compile_definitions(outsider_test PRIVATE TDAHER_BINARY="$<TARGET_FILE:tdaher>"
  TDAHER_CONFIG_DIR="${PROJECT_SOURCE_DIR}/config" TDAHER_PROFILE_DIR="${PROJECT_SOURCE_DIR}/deploy/dds")

# Three hosts over emulated links (link_emulator: TAP devices in three namespaces, switched with
# 2 ms delay, 1 % loss and 100 Mbit/s per host, netem's job, which this kernel lacks): the replay
# in A, the learner and 2 actors in B, 2 actors in C, unicast peers, UDP only, datagrams of one
# Ethernet frame (dds.max_message_size=1472); FetchReach to >= 0.9 in 10,000 env steps once per
# vendor (domains 144, 145). Exit 77 (skipped) without namespaces or /dev/net/tun. It replaces the
# two-host veth test in ctest (same checks, one more host, lossy links); multihost_netns_test.sh
# stays for the other discovery ways by hand (docs/cluster.md).
add_executable(link_emulator link_emulator.cc)
target_link_libraries(link_emulator PRIVATE CLI11::CLI11 tdaher_warnings)
foreach(pair IN ITEMS "fastdds;144" "cyclonedds;145")
  list(GET pair 0 vendor)
  list(GET pair 1 domain)
  add_test(NAME MultiHostNetem.${vendor}
    COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/multihost_netem_test.sh $<TARGET_FILE:tdaher> $<TARGET_FILE:link_emulator>
            ${PROJECT_SOURCE_DIR}/config/fetch_reach.yaml ${vendor} ${domain} dds.max_message_size=1472)
  # Above the script's own 300 s bound, so that its trap, not a kill, ends a hung run.
  set_tests_properties(MultiHostNetem.${vendor} PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 420 ${TDAHER_FAST_DDS_TEST_ENV})
endforeach()

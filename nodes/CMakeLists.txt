# nodes: the actor, replay and learner processes of the distributed (async) run — the algorithm
# libraries adapted to the DDS wire, and the monitor that watches them. Nothing below this folder
# includes a vendor header.
add_library(tdaher_nodes src/participant.cc src/run_id.cc src/wire_checks.cc src/heartbeat.cc src/sender_binding.cc src/loop_watchdog.cc src/actor_node.cc src/replay_node.cc src/learner_node.cc src/monitor.cc)
add_library(tdaher::nodes ALIAS tdaher_nodes)
target_include_directories(tdaher_nodes PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(tdaher_nodes PUBLIC tdaher::experiment tdaher::dds PRIVATE tdaher::console tdaher::launch tdaher_warnings)
find_package(Threads REQUIRED)
target_link_libraries(tdaher_nodes PUBLIC Threads::Threads)

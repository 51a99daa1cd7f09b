# launch: the local process supervisor behind `tdaher train` (children, restarts, clean stop).
add_library(tdaher_launch src/stop_signals.cc src/supervisor.cc)
add_library(tdaher::launch ALIAS tdaher_launch)
target_include_directories(tdaher_launch PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(tdaher_launch PRIVATE tdaher_warnings)

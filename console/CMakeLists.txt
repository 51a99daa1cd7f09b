# console: what a long command shows on a terminal (a live progress line); nothing else.
add_library(tdaher_console src/progress_line.cc)
add_library(tdaher::console ALIAS tdaher_console)
target_include_directories(tdaher_console PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(tdaher_console PRIVATE tdaher_warnings)

# paths: where an installed tdaher finds its data (share/tdaher beside the binary's bin/).
add_library(tdaher_paths src/install_dir.cc)
add_library(tdaher::paths ALIAS tdaher_paths)
target_include_directories(tdaher_paths PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(tdaher_paths PRIVATE tdaher_warnings)

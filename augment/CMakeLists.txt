# augment: workspace transforms applied through the observation layouts, the batch augmenter and
# the participation-factor schedules.
# Its parameter struct alone (transform_ranges.h), for config/ to embed without linking the library.
add_library(tdaher_augment_params INTERFACE)
target_include_directories(tdaher_augment_params INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
add_library(tdaher_augment src/transform.cc src/augmenter.cc src/participation.cc)
add_library(tdaher::augment ALIAS tdaher_augment)
target_include_directories(tdaher_augment PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(tdaher_augment PUBLIC tdaher::envs tdaher::replay PRIVATE tdaher_warnings)

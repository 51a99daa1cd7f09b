# plot: learning curves from progress.csv files (curves.h: columns, grouping by config but for the
# seed, mean ± std; pure data) and their PNG figure through PLplot's pngcairo driver (figure.h).
add_library(tdaher_plot src/curves.cc src/figure.cc)
add_library(tdaher::plot ALIAS tdaher_plot)
target_include_directories(tdaher_plot PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(tdaher_plot PUBLIC tdaher::config PRIVATE PkgConfig::PLPLOT tdaher_warnings)

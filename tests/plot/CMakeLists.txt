# The plot library's data side (columns, grouping, mean ± std, errors) and `tdaher plot` end to
# end (the real binary writes a PNG of the requested size).
tdaher_add_test(plot_test SOURCES curves_test.cc plot_command_test.cc LIBS tdaher::plot)
add_dependencies(plot_test tdaher)
target_compile_definitions(plot_test PRIVATE TDAHER_BINARY="$<TARGET_FILE:tdaher>")
target_include_directories(plot_test PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/../app)  # run_tdaher.h

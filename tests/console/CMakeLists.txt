tdaher_add_test(console_test SOURCES progress_line_test.cc LIBS tdaher::console)

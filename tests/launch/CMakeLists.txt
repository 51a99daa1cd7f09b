tdaher_add_test(launch_test SOURCES supervisor_test.cc LIBS tdaher::launch)

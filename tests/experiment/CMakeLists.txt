tdaher_add_test(experiment_test SOURCES run_folder_test.cc schedule_test.cc LIBS tdaher::experiment)

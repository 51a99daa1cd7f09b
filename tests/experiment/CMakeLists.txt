tdaher_add_test(experiment_test SOURCES actor_loop_test.cc eval_rounds_test.cc learner_service_test.cc replay_service_test.cc run_folder_test.cc
  schedule_test.cc actor_count_test.cc LIBS tdaher::experiment)

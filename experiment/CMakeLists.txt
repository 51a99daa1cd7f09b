# experiment: what the in-process trainer and the distributed nodes share (no DDS): the builders
# of a run's parts and random streams, the run folder (progress.csv, checkpoints, a run's policy),
# the schedule's numbers and the batches both schedules learn from.
add_library(tdaher_experiment src/actor_loop.cc src/batch_source.cc src/builders.cc src/checked_file.cc src/learner_service.cc src/replay_service.cc src/run_folder.cc src/trained_policy.cc
  src/eval_rounds.cc src/schedule.cc src/actor_count.cc)
add_library(tdaher::experiment ALIAS tdaher_experiment)
target_include_directories(tdaher_experiment PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(tdaher_experiment PUBLIC tdaher::actor tdaher::augment tdaher::config tdaher::learner tdaher::replay PRIVATE tdaher_warnings)

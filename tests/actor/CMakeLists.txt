tdaher_add_test(actor_test SOURCES rollout_worker_test.cc LIBS tdaher::actor)

tdaher_add_test(replay_test SOURCES episode_store_test.cc her_sampler_test.cc rate_limiter_test.cc LIBS tdaher::replay)

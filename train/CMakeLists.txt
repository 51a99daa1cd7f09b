# train: the in-process lockstep trainer (the baselines HER loop), usable as a library.
add_library(tdaher_train src/lockstep_trainer.cc src/trainer_checkpoint.cc)
add_library(tdaher::train ALIAS tdaher_train)
target_include_directories(tdaher_train PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
# The workers' episodes run on OpenMP's thread pool, the learner's (lockstep_trainer.cc).
find_package(OpenMP REQUIRED)
target_link_libraries(tdaher_train PUBLIC tdaher::experiment PRIVATE OpenMP::OpenMP_CXX tdaher_warnings)

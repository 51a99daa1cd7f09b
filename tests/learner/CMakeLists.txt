# learner: MLP backprop, Adam, normaliser and DDPG update maths, checkpoints, policy broadcast.
foreach(suite mlp adam normalizer ddpg)
  tdaher_add_test(learner_${suite}_test
    SOURCES ${suite}_test.cc
    LIBS tdaher::learner tdaher_eigen_gcc12_workaround)
endforeach()

# The no-allocation checks need Eigen's EIGEN_RUNTIME_NO_MALLOC guard compiled into the learner
# code itself, with assertions on, so this binary builds its own copy of the learner sources.
find_package(OpenMP REQUIRED)
get_target_property(learner_dir tdaher_learner SOURCE_DIR)
get_target_property(learner_sources tdaher_learner SOURCES)
list(TRANSFORM learner_sources PREPEND ${learner_dir}/)
tdaher_add_test(learner_no_alloc_test
  SOURCES no_alloc_test.cc ${learner_sources}
  LIBS Eigen3::Eigen tdaher::util OpenMP::OpenMP_CXX tdaher_eigen_gcc12_workaround)
target_include_directories(learner_no_alloc_test PRIVATE ${learner_dir}/include)
target_compile_definitions(learner_no_alloc_test PRIVATE EIGEN_RUNTIME_NO_MALLOC
                           EIGEN_DONT_PARALLELIZE)
target_compile_options(learner_no_alloc_test PRIVATE -UNDEBUG)

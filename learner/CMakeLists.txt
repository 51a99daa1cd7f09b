# learner: the DDPG + HER update of openai baselines (her/ddpg.py) in float32 on Eigen:
# MLPs with hand-written backprop, Adam, running normalisers, policy broadcast and checkpoints.
# Its hyperparameter struct alone (ddpg_hyperparams.h), for config/ to embed without linking the library.
add_library(tdaher_learner_params INTERFACE)
target_include_directories(tdaher_learner_params INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
add_library(tdaher_learner
  src/actor_io.cc
  src/adam.cc
  src/ddpg.cc
  src/ddpg_checkpoint.cc
  src/gemm.cc
  src/mlp.cc
  src/normalizer.cc
  src/policy.cc)
add_library(tdaher::learner ALIAS tdaher_learner)
target_include_directories(tdaher_learner PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
# Learner threads (DdpgConfig::threads) cut each update's batch into slices that OpenMP's thread
# pool runs at once; each slice's GEMMs stay serial (Eigen's own GEMM threads reach 1.24x on two
# cores against the slices' 1.88x: docs/results/scaling.md), so Eigen must not parallelise too.
find_package(OpenMP REQUIRED)
target_link_libraries(tdaher_learner PUBLIC Eigen3::Eigen tdaher::util PRIVATE OpenMP::OpenMP_CXX tdaher_warnings)
target_compile_definitions(tdaher_learner PUBLIC EIGEN_DONT_PARALLELIZE)
# Eigen's GEMM kernel, a vendor's like libfastrtps or libmujoco, which run uninstrumented anyway:
# under ASan + UBSan it is 70x slower (58 ms against 0.8 ms for 256^3), so the sanitizer preset
# compiles src/gemm.cc, the one file that instantiates it, without them.
option(TDAHER_SANITIZE_GEMM "Instrument Eigen's GEMM kernel (learner/src/gemm.cc) in sanitizer builds" ON)
if(NOT TDAHER_SANITIZE_GEMM)
  set_source_files_properties(src/gemm.cc PROPERTIES COMPILE_OPTIONS "-fno-sanitize=all")
endif()

# GCC 12 reports its own self-initialised `__Y` in avx512fintrin.h's _mm512_undefined_*() as
# -Wmaybe-uninitialized wherever Eigen's AVX-512 packet code is inlined into ours (fixed in
# GCC 13). Our targets that compile Eigen expressions link this to silence that false positive.
add_library(tdaher_eigen_gcc12_workaround INTERFACE)
target_compile_options(tdaher_eigen_gcc12_workaround INTERFACE
  $<$<AND:$<CXX_COMPILER_ID:GNU>,$<VERSION_LESS:$<CXX_COMPILER_VERSION>,13>>:-Wno-maybe-uninitialized>)
target_link_libraries(tdaher_learner PRIVATE tdaher_eigen_gcc12_workaround)

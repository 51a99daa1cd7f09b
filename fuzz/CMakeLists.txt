# libFuzzer harnesses (preset "fuzz": clang-14 with ASan + UBSan; fuzz/run.sh builds and runs
# them). Each feeds arbitrary bytes to one loader or validator of untrusted input and checks what
# must hold when the input is accepted; a crash, a sanitizer report or a failed check is a finding.
if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "TDAHER_FUZZ needs clang (libFuzzer): use the fuzz preset (cmake --preset fuzz)")
endif()

function(tdaher_add_fuzzer name)
  cmake_parse_arguments(F "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${F_SOURCES})
  target_link_libraries(${name} PRIVATE ${F_LIBS} tdaher_warnings)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
endfunction()

tdaher_add_fuzzer(fuzz_config SOURCES config_fuzz.cc LIBS tdaher::config)
tdaher_add_fuzzer(fuzz_learner_checkpoint SOURCES learner_checkpoint_fuzz.cc LIBS tdaher::learner ZLIB::ZLIB)
tdaher_add_fuzzer(fuzz_replay_checkpoint SOURCES replay_checkpoint_fuzz.cc LIBS tdaher::replay)
tdaher_add_fuzzer(fuzz_episode SOURCES episode_fuzz.cc LIBS tdaher::replay)
tdaher_add_fuzzer(fuzz_policy_weights SOURCES policy_weights_fuzz.cc LIBS tdaher::learner)
# Writes the binary seeds of the corpus (fuzz/corpus/*): fuzz_seeds DIR
add_executable(fuzz_seeds make_seeds.cc)
target_link_libraries(fuzz_seeds PRIVATE tdaher::learner tdaher::replay tdaher_warnings)
tdaher_add_fuzzer(fuzz_wire SOURCES wire_fuzz.cc LIBS tdaher::nodes tdaher::experiment)

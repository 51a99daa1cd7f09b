# GoogleTest suites, one folder per library; each test binary is registered with ctest.
find_package(GTest REQUIRED)
include(GoogleTest)

# Per-test limit; the sanitizer build (preset debug) raises it: its tests run several times slower.
set(TDAHER_TEST_TIMEOUT 600 CACHE STRING "ctest TIMEOUT of each GoogleTest test, seconds")

# Debian's Fast DDS 2.9 deletes, with each DataReader, an object its statistics module allocated,
# with the wrong size: ASan reports new-delete-type-mismatch inside libfastrtps
# (tests/sanitizers/README.md). ASan cannot suppress that report by library, so in the sanitizer
# build that one check is off for the test binaries that create Fast DDS readers (FAST_DDS), and
# only for them.
if(CMAKE_CXX_FLAGS MATCHES "sanitize=address")
  set(TDAHER_FAST_DDS_TEST_ENV ENVIRONMENT_MODIFICATION "ASAN_OPTIONS=string_append::new_delete_type_mismatch=0")
endif()

# tdaher_add_test(name [FAST_DDS] SOURCES... LIBS...): one gtest binary, tests discovered at build time.
function(tdaher_add_test name)
  cmake_parse_arguments(T "FAST_DDS" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest_main tdaher_warnings)
  set(props TIMEOUT ${TDAHER_TEST_TIMEOUT})
  if(T_FAST_DDS)
    list(APPEND props ${TDAHER_FAST_DDS_TEST_ENV})
  endif()
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 120 PROPERTIES ${props})
endfunction()

foreach(dir envs config augment replay learner actor experiment train launch dds console nodes render plot app python)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()

# GoogleTest suites, one folder per library; each test binary is registered with ctest.
find_package(GTest REQUIRED)
include(GoogleTest)

# Per-test limit; the sanitizer build (preset debug) raises it: its tests run several times slower.
set(TDAHER_TEST_TIMEOUT 600 CACHE STRING "ctest TIMEOUT of each GoogleTest test, seconds")

# tdaher_add_test(name SOURCES... LIBS...): one gtest binary, tests discovered at build time.
function(tdaher_add_test name)
  cmake_parse_arguments(T "" "" "SOURCES;LIBS" ${ARGN})
  add_executable(${name} ${T_SOURCES})
  target_link_libraries(${name} PRIVATE ${T_LIBS} GTest::gtest_main tdaher_warnings)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 120 PROPERTIES TIMEOUT ${TDAHER_TEST_TIMEOUT})
endfunction()

foreach(dir envs config augment replay learner actor experiment train launch dds console nodes render plot app)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${dir}/CMakeLists.txt)
    add_subdirectory(${dir})
  endif()
endforeach()

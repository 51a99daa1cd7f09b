cmake_minimum_required(VERSION 3.25)
project(tdaher VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

option(TDAHER_BUILD_TESTS "Build the GoogleTest suite" ON)
option(TDAHER_BUILD_BENCH "Build the Google Benchmark programs" ON)
option(TDAHER_NATIVE "Optimise for this machine's CPU (-march=native)" ON)
option(TDAHER_FUZZ "Build the libFuzzer harnesses in fuzz/ (clang only: the fuzz preset)" OFF)
if(TDAHER_NATIVE)
  add_compile_options(-march=native)
endif()
# The Python module (python/) is a shared object that links our static libraries.
set(CMAKE_POSITION_INDEPENDENT_CODE ON)

# Every dependency comes from Debian 12's packages (deploy/setup.sh installs them).
find_package(mujoco 2.2 REQUIRED)
find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(CLI11 REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(ZLIB REQUIRED)  # crc32 of the checkpoints (util/crc32.h)
# rendering (render/): headless EGL with libglvnd's desktop OpenGL (not libGL/GLX: MuJoCo's GL
# loader must find eglGetProcAddress), and FFmpeg's libraries for H.264 MP4
find_package(PkgConfig REQUIRED)
pkg_check_modules(TDAHER_GL REQUIRED IMPORTED_TARGET egl opengl)
pkg_check_modules(TDAHER_FFMPEG REQUIRED IMPORTED_TARGET libavcodec libavformat libswscale libavutil)
# PLplot (libplplot-dev) ships no CMake package, only pkg-config files; `tdaher plot` draws with it.
pkg_check_modules(PLPLOT REQUIRED IMPORTED_TARGET plplot)
# `tdaher export --onnx`: ONNX's protobuf classes and its model checker (libonnx-dev).
find_package(Protobuf REQUIRED)
find_package(ONNX REQUIRED)
# `import tdaher` (python/): pybind11 for Debian's own python3, where setup.sh installs NumPy and
# ONNX's Python package (a python3 earlier on PATH, e.g. pyenv's, has neither).
if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  set(Python3_EXECUTABLE /usr/bin/python3)
endif()
find_package(Python3 COMPONENTS Interpreter Development.Module)
if(Python3_FOUND)
  find_package(pybind11 CONFIG)
endif()
if(Python3_FOUND AND pybind11_FOUND)
  set(TDAHER_PYTHON_DEFAULT ON)
else()
  set(TDAHER_PYTHON_DEFAULT OFF)
endif()
option(TDAHER_PYTHON "Build the Python module (import tdaher; needs python3-dev and pybind11-dev)" ${TDAHER_PYTHON_DEFAULT})

# Warnings for our own code only; vendor headers are included as system headers. -Werror=switch: a
# switch over an enum that misses one of its values (a message kind of dds/messages.def) does not build.
add_library(tdaher_warnings INTERFACE)
target_compile_options(tdaher_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Werror=switch
                       -Wno-sign-conversion)

add_subdirectory(paths)
add_subdirectory(util)
add_subdirectory(envs)
foreach(lib config replay augment learner actor experiment train launch dds console nodes render plot policy_export)
  if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/${lib}/CMakeLists.txt)
    add_subdirectory(${lib})
  endif()
endforeach()
add_subdirectory(app)
if(TDAHER_PYTHON)
  add_subdirectory(python)
endif()

if(TDAHER_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(TDAHER_BUILD_BENCH)
  add_subdirectory(bench)
endif()

if(TDAHER_FUZZ)
  add_subdirectory(fuzz)
endif()

include(deploy/package.cmake)

#!/usr/bin/env bash
# Installs, idempotently, every Debian 12 package TDAHER needs to build, test and run.
# Only packages that are missing are installed; `apt-get update` runs only when something is missing.
# Usage: deploy/setup.sh            (as root, or as a user with sudo)
set -euo pipefail

packages=(
  # toolchain
  build-essential cmake ninja-build pkg-config git
  # simulation and maths
  libmujoco-dev libeigen3-dev
  # (Debian's mujoco CMake package names qhull's include folder)
  libqhull-dev
  # config, command line, JSON
  libyaml-cpp-dev libcli11-dev nlohmann-json3-dev
  # checksums of checkpoints (crc32)
  zlib1g-dev
  # the learner's matrix products (JIT GEMM kernels); oneDNN for learner_bench's comparison, whose
  # CMake package looks for OpenCL (a Recommends of libdnnl-dev, which --no-install-recommends skips:
  # without it configuring fails on a fresh machine)
  libxsmm-dev libdnnl-dev ocl-icd-opencl-dev
  # tests and benchmarks
  googletest libgtest-dev libgmock-dev libbenchmark-dev
  # the learner benchmark's BLAS comparison (learner_bench_openblas, learner_bench_blis)
  libopenblas-dev libblis-dev
  # DDS: Fast DDS 2.9 with its IDL generator, Cyclone DDS 0.10 with idlc and tools
  libfastrtps-dev fastddsgen cyclonedds-dev cyclonedds-tools
  # DDS Security: `tdaher security init` makes the run's CA, certificates and signed documents
  # with the openssl command (Cyclone's security plugins come with libddsc0debian)
  openssl
  # the Debian package: dpkg-shlibdeps computes its Depends (cpack -G DEB)
  dpkg-dev
  # network namespaces for the multi-host tests
  iproute2
  # `tdaher render`: headless EGL + OpenGL from Mesa (llvmpipe without a GPU), and FFmpeg's
  # libraries for H.264 MP4 (libavcodec has libx264)
  libegl-dev libopengl-dev libgl-dev libegl-mesa0 libgl1-mesa-dri
  libavcodec-dev libavformat-dev libswscale-dev libavutil-dev
  # plots of results (`tdaher plot`): PLplot has a C API callable from C++ and a cairo PNG driver
  # (pngcairo), both in Debian; gnuplot would be a separate program to drive through a pipe
  libplplot-dev plplot-driver-cairo
  # a real terminal for the monitor's test (tests/app/monitor_tmux_test.sh)
  tmux
  # `import tdaher` (python/): pybind11 for Debian's python3, NumPy; `tdaher export --onnx`: ONNX's
  # C++ protobuf classes and checker; its tests check the graph with ONNX's Python package
  python3-dev pybind11-dev python3-numpy libonnx-dev libprotobuf-dev python3-onnx
  # fuzzing (fuzz/run.sh, in CI): clang with libFuzzer and the sanitizer runtimes
  clang-14 libclang-rt-14-dev
  # the format check (.ci/check_format.sh, in CI): the repository's .clang-format
  clang-format-14
  # OpenMP for clang (the learner's threads; GCC's libgomp comes with build-essential)
  libomp-14-dev
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "setup: all ${#packages[@]} packages are installed"
  exit 0
fi

sudo=""
if [ "$(id -u)" -ne 0 ]; then
  command -v sudo >/dev/null || { echo "setup: need root (or sudo) to install: ${missing[*]}" >&2; exit 1; }
  sudo=sudo
fi
echo "setup: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
$sudo apt-get update -q
$sudo apt-get install -y -q --no-install-recommends "${missing[@]}"
echo "setup: done"

#!/usr/bin/env bash
# The developer's entry point: installs what is missing, configures, builds, then runs.
#
#   toolchain/dev.sh run   [daemon options]   the appliance on the simulated board
#   toolchain/dev.sh test  [ctest options]    the whole test suite
#   toolchain/dev.sh build                    only install and build
#   toolchain/dev.sh bench core|sim|calib|sense|render|web|login-flood|attacks|soak|memory [args]  a benchmark, printing JSON
#                                                 (render needs --calibration DIR)
#   toolchain/dev.sh fuzz  [seconds]          the LUT loader under libFuzzer (a clang build
#                                             in build-fuzz/, seeded with a small table)
#   toolchain/dev.sh fuzz  NAME [seconds]     a parser under libFuzzer: board, mesh, case,
#                                             findings, settings, frame_index, scenario
#                                             or gltf
#
# Environment:
#   TOUCHSHELL_BUILD_DIR   build folder (default: build/ in the checkout)
#   TOUCHSHELL_BUILD_TYPE  CMake build type (default: Release, at -O2; RelWithDebInfo adds
#                          debug information, and up to twice the build time)
#   TOUCHSHELL_SANITIZE    "address,undefined" or a subset: builds with the sanitizers
#   CI=true                warnings become errors, and tests that cannot run fail
set -euo pipefail

root=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
command=${1:-}
[ $# -gt 0 ] && shift

case "$command" in
  run|test|build|bench|fuzz) ;;
  *)
    sed -n '2,20p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//' >&2
    exit 2
    ;;
esac

if [ "$command" = fuzz ]; then
  "$root/toolchain/setup-host.sh" --fuzz
else
  "$root/toolchain/setup-host.sh"
fi

if [ "$command" = fuzz ]; then
  # A separate clang build with libFuzzer, ASan and UBSan instrumentation, of the fuzzed
  # parsers' libraries only. `fuzz [seconds]`: the LUT loader, seeded with a table built from
  # the simulated rig. `fuzz NAME [seconds] [libFuzzer options]`: one parser of
  # tests/fuzz/parser_targets.h (board, mesh, case, findings, settings, frame_index, scenario,
  # gltf), from its corpus in tests/fuzz/corpus/NAME; what it finds new is kept in
  # build-fuzz/NAME-corpus (merge it into the repository's with -merge=1 when it is worth
  # keeping).
  fuzz_build=${TOUCHSHELL_FUZZ_BUILD_DIR:-$root/build-fuzz}
  CC=clang CXX=clang++ cmake -S "$root" -B "$fuzz_build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo \
    -DTOUCHSHELL_FUZZ=ON -DBUILD_TESTING=OFF -DTOUCHSHELL_BENCHMARKS=OFF >/dev/null
  case "${1:-}" in
    board|mesh|case|findings|settings|frame_index|scenario|gltf)
      name=$1
      seconds=${2:-60}
      shift $(( $# < 2 ? $# : 2 ))
      cmake --build "$fuzz_build" --target "${name}_fuzzer"
      mkdir -p "$fuzz_build/$name-corpus"
      echo "dev: fuzzing the $name parser for $seconds s"
      exec "$fuzz_build/tests/fuzz/${name}_fuzzer" -max_total_time="$seconds" -max_len=65536 "$@" \
        "$fuzz_build/$name-corpus" "$root/tests/fuzz/corpus/$name"
      ;;
  esac
  seconds=${1:-60}
  cmake --build "$fuzz_build" --target lut_fuzzer lut_seed
  corpus="$fuzz_build/lut-corpus"
  mkdir -p "$corpus"
  [ -f "$corpus/seed.bin" ] || "$fuzz_build/tests/fuzz/lut_seed" "$corpus/seed.bin"
  echo "dev: fuzzing the LUT loader for $seconds s"
  exec "$fuzz_build/tests/fuzz/lut_fuzzer" -max_total_time="$seconds" -max_len=131072 "$corpus"
fi

build=${TOUCHSHELL_BUILD_DIR:-$root/build}
config=(-G Ninja -DCMAKE_BUILD_TYPE="${TOUCHSHELL_BUILD_TYPE:-Release}")
[ "${CI:-}" = "true" ] && config+=(-DTOUCHSHELL_WERROR=ON)
if [ -n "${TOUCHSHELL_SANITIZE:-}" ]; then
  config+=(-DTOUCHSHELL_SANITIZE="${TOUCHSHELL_SANITIZE}")
fi

cmake -S "$root" -B "$build" "${config[@]}" >/dev/null
cmake --build "$build"

case "$command" in
  run)
    echo "dev: running touchshelld on board/sim (Ctrl-C stops it)"
    exec "$build/firmware/app/touchshelld" --board "$root/board/sim/board.json" "$@"
    ;;
  test)
    # Sharing the two cores between test processes; each test is single-threaded or
    # sizes its own threads.
    exec ctest --test-dir "$build" --output-on-failure -j "$(nproc)" "$@"
    ;;
  bench)
    which=${1:-}
    case "$which" in
      core|sim|calib) shift ;;
      # Sensing has its own benchmark command, with the OpenCV baseline in the same run.
      sense) shift; exec "$build/firmware/cli/touchshell" bench sense --board "$root/board/sim" "$@" ;;
      # The head at the projector's resolution, on this thread and on the render thread.
      render) shift; exec "$build/firmware/cli/touchshell" bench render "$@" ;;
      # The web panel under load (10 event streams and wrk on loopback) against sensing.
      web) shift; TOUCHSHELL_BUILD_DIR="$build" exec python3 "$root/bench/web/load_bench.py" "$@" ;;
      login-flood) shift; TOUCHSHELL_BUILD_DIR="$build" exec python3 "$root/bench/web/login_flood.py" "$@" ;;
      attacks) shift; TOUCHSHELL_BUILD_DIR="$build" exec python3 "$root/bench/web/attacks.py" "$@" ;;
      # A day's use sped up (taps, mode switches, recalibrations, panel clients), sampled.
      soak) shift; TOUCHSHELL_BUILD_DIR="$build" exec python3 "$root/bench/soak/soak.py" "$@" ;;
      # The daemon's memory in training, against a baseline build in the same run.
      memory) shift; TOUCHSHELL_BUILD_DIR="$build" exec python3 "$root/bench/memory/training_memory.py" "$@" ;;
      *) echo "dev: bench needs a program: core (ray casting), sim (simulated frames), calib (scan, LUT), sense (per frame set), render (--calibration DIR), web (the panel under load), login-flood (logins from many addresses), attacks (slowloris|header-flood|none), soak (--minutes N) or memory (--state-dir DIR)" >&2; exit 2 ;;
    esac
    exec "$build/bench/${which}_bench" --benchmark_format=json "$@"
    ;;
  build) ;;
esac

#!/usr/bin/env bash
# The unit tests of the aarch64 cross build (toolchain/cross-aarch64.sh), each gtest case run
# by ctest under qemu-aarch64 with the arm64 sysroot (the toolchain file's
# CMAKE_CROSSCOMPILING_EMULATOR). It names the tests it leaves out and why, and reports
# passed, failed and skipped.
#
# usage: toolchain/qemu-test.sh [--list] [--only REGEX] [ctest options]
#   --list         print what would run and what is left out, run nothing
#   --only REGEX   run only the tests (of those not left out) whose names match REGEX. Not
#                  ctest's -R: the selection is by number (-I), and ctest adds -R's tests to
#                  it, the left-out ones too.
#
# Environment: TOUCHSHELL_AARCH64_BUILD_DIR (default build-aarch64/), TOUCHSHELL_TEST_JOBS
# (ctest -j, default 2; the tests run under nice).
set -euo pipefail

here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
root=$(cd "$here/.." && pwd)
build=${TOUCHSHELL_AARCH64_BUILD_DIR:-$root/build-aarch64}
jobs=${TOUCHSHELL_TEST_JOBS:-2}
list_only=false
only=
while [ $# -gt 0 ]; do
  case $1 in
    --list) list_only=true; shift ;;
    --only) [ $# -ge 2 ] || { echo "qemu-test: --only needs a regular expression" >&2; exit 2; }; only=$2; shift 2 ;;
    *) break ;;
  esac
done
for arg in "$@"; do
  case $arg in
    -R|--tests-regex|-R*) echo "qemu-test: use --only REGEX, not ctest's $arg (it would add the left-out tests back)" >&2; exit 2 ;;
  esac
done

[ -f "$build/CTestTestfile.cmake" ] || { echo "qemu-test: no build in $build; run toolchain/cross-aarch64.sh" >&2; exit 1; }
grep -q '^TOUCHSHELL_QEMU_AARCH64:' "$build/CMakeCache.txt" \
  || { echo "qemu-test: $build is not the aarch64 cross build" >&2; exit 1; }

# What is left out, as "ctest regex :: why" or "binary:NAME :: why" (every test of that gtest
# program). Everything else runs.
#
# Subprocesses: qemu-aarch64 (user mode) runs one aarch64 process; when it calls execve, the
# kernel runs the new program natively, and an aarch64 one fails with ENOEXEC unless the
# host has qemu registered with binfmt_misc (this one has no binfmt_misc, and registering it
# changes the whole host). So the tests that start touchshelld or touchshell are left out;
# host programs (systemd-analyze) run natively and stay in.
spawn='starts the aarch64 touchshelld or touchshell as a subprocess (see above)'
exclusions=(
  "binary:cli_tests :: every test runs the touchshell tool: $spawn"
  "binary:api_tests :: every test talks HTTP to a touchshelld it starts: $spawn"
  "(^|/)(StopSignal|Touchshelld)\. :: touchshelld_test.cpp runs the daemon: $spawn"
  "^Lifecycle\.FirstBootCalibratesTheNextTrainsAtOnceTheButtonRecalibratesADamagedTableIsRefused$ :: runs the daemon, which runs the tool to calibrate: $spawn"
  "^Systemd\.(ReadyThenWatchdogPingsAtHalfTheInterval|PingsStopWhenTheMainLoopHangs)$ :: runs the daemon under a fake NOTIFY_SOCKET: $spawn"
  "^StorePowerLoss\. :: kills touchshell store writers at random points: $spawn"
  # Not unit tests of the aarch64 programs.
  "^layers\. :: host CMake scripts that check the layer rules at configure time: nothing aarch64 in them (the native build runs them)"
  "^Browser\.Panel$ :: Debian's chromium (amd64) and Playwright drive the daemon over HTTP: a system test, and $spawn"
  "^Package\.DebianPackage$ :: runs the unpacked programs natively and wants the host's architecture; cross-aarch64.sh makes the arm64 .deb and checks it with dpkg-deb"
)

# ctest's regular expressions have a size limit that a whole program's names exceed, so the
# selection is by test number (ctest -I FILE).
declare -A number=() left_out=()
names=()
while read -r n name; do
  number[$name]=$n
  names+=("$name")
done < <(ctest --test-dir "$build" -N | sed -n 's/^ *Test *#\([0-9]*\): \(.*\)$/\1 \2/p')
echo "qemu-test: ${#names[@]} tests in $build"

for rule in "${exclusions[@]}"; do
  pattern=${rule%% :: *}
  if [[ $pattern == binary:* ]]; then
    file="$build/tests/${pattern#binary:}[1]_tests.cmake"  # gtest_discover_tests' list
    [ -f "$file" ] || { echo "qemu-test: no $file (not built?)" >&2; exit 1; }
    mapfile -t matched < <(sed -n 's/^ *add_test( *\[=\[\([^]]*\)\]=\].*/\1/p' "$file" | while read -r name; do
      for full in "${names[@]}"; do [[ $full == "$name" || $full == "$name  #"* ]] && echo "$full"; done
    done)
  else
    mapfile -t matched < <(ctest --test-dir "$build" -N -R "$pattern" | sed -n 's/^ *Test *#[0-9]*: //p')
  fi
  echo "qemu-test: left out (${#matched[@]}): ${rule#* :: }"
  for name in "${matched[@]}"; do
    left_out[$name]=1
    echo "    $name"
  done
done

declare -A wanted=()
if [ -n "$only" ]; then
  while read -r name; do wanted[$name]=1; done < <(ctest --test-dir "$build" -N -R "$only" | sed -n 's/^ *Test *#[0-9]*: //p')
  echo "qemu-test: --only '$only' names ${#wanted[@]} tests"
fi
selected=() selected_names=()
for name in "${names[@]}"; do
  [ -z "${left_out[$name]:-}" ] || continue
  [ -z "$only" ] || [ -n "${wanted[$name]:-}" ] || continue
  selected+=("${number[$name]}")
  selected_names+=("$name")
done
excluded=${#left_out[@]}
echo "qemu-test: running ${#selected[@]}, leaving out $excluded"
if $list_only; then
  printf '    %s\n' "${selected_names[@]}"
  exit 0
fi
[ ${#selected[@]} -gt 0 ] || { echo "qemu-test: nothing to run" >&2; exit 1; }
selection="$build/qemu-test.selection"
echo "0,0,0,$(IFS=,; echo "${selected[*]}")" >"$selection"

log="$build/qemu-test.log"
start=$SECONDS
set +e
nice -n 19 ctest --test-dir "$build" --output-on-failure -j "$jobs" -I "$selection" "$@" 2>&1 | tee "$log"
rc=${PIPESTATUS[0]}
set -e
summary=$(grep -E '[0-9]+% tests passed' "$log" | tail -1)
failed=$(sed -n 's/.*tests passed, \([0-9]*\) tests failed out of.*/\1/p' <<<"$summary")
ran=$(sed -n 's/.*tests failed out of \([0-9]*\).*/\1/p' <<<"$summary")
skipped=$(grep -cE '\*\*\*Skipped' "$log" || true)
echo "qemu-test: ${ran:-?} run under qemu-aarch64 in $((SECONDS - start)) s:" \
     "$(( ${ran:-0} - ${failed:-0} - skipped )) passed, ${failed:-?} failed, $skipped skipped (by the test itself);" \
     "$excluded left out (listed above); log: $log"
exit "$rc"

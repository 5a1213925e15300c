#!/usr/bin/env bash
# The aarch64 (arm64) cross build of touchshell on an amd64 Debian 12 host: the daemon, the
# tool and the unit tests, into build-aarch64/, and the arm64 Debian package.
#
# usage: toolchain/cross-aarch64.sh [--sysroot-only] [--no-package]
#   --sysroot-only  install the host tools and make the sysroot, build nothing
#   --no-package    build, but make no .deb
#
# Idempotent, in four steps, each skipped when done:
#  1. the host tools of debian-packages-arm64.txt's [host] list: setup-host.sh --aarch64
#  2. the sysroot: the [sysroot] list of Debian's arm64 packages and their dependencies,
#     unpacked by mmdebstrap --variant=extract (no maintainer scripts, nothing installed on
#     the host) into $TOUCHSHELL_AARCH64_CACHE (default build-aarch64-sysroot/ in the
#     checkout), once; made again only when the list changes
#  3. CMake with toolchain/aarch64.cmake into $TOUCHSHELL_AARCH64_BUILD_DIR (default
#     build-aarch64/), no benchmarks; ninja builds everything else (the daemon, the tool,
#     the unit tests) under nice, $TOUCHSHELL_JOBS jobs (default 2)
#  4. cpack: build-aarch64/package/touchshell_<version>_arm64.deb
#
# Then toolchain/qemu-test.sh runs the unit tests under qemu-aarch64.
set -euo pipefail

here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
root=$(cd "$here/.." && pwd)
cache=${TOUCHSHELL_AARCH64_CACHE:-$root/build-aarch64-sysroot}
build=${TOUCHSHELL_AARCH64_BUILD_DIR:-$root/build-aarch64}
jobs=${TOUCHSHELL_JOBS:-2}
lists="$here/debian-packages-arm64.txt"

sysroot_only=false
package=true
for arg in "$@"; do
  case "$arg" in
    --sysroot-only) sysroot_only=true ;;
    --no-package) package=false ;;
    *) sed -n '2,8p' "${BASH_SOURCE[0]}" | sed 's/^# \{0,1\}//' >&2; exit 2 ;;
  esac
done

start=$SECONDS
step_start=$SECONDS
say() { echo "cross-aarch64: $*"; }
took() { say "$1 took $((SECONDS - step_start)) s"; step_start=$SECONDS; }

# The packages of one [section] of debian-packages-arm64.txt.
. "$here/apt-lists.sh"
list() { package_list "$lists" "$1"; }

if [ "$(id -u)" -eq 0 ]; then
  as_root=()
elif command -v sudo >/dev/null 2>&1; then
  as_root=(sudo)
else
  as_root=(false)  # only needed to make the sysroot: then it fails, saying why below
fi

# 1. host tools
"$here/setup-host.sh" --aarch64

# 2. the sysroot. Its stamp is the package list and this script's sysroot recipe version: a
# changed list makes it again (in a new folder, swapped in when complete).
recipe=2
stamp_text="recipe $recipe; $(list sysroot | tr '\n' ' ')"
if [ -f "$cache/stamp" ] && [ "$(cat "$cache/stamp")" = "$stamp_text" ]; then
  say "sysroot present: $cache/root ($(du -sh "$cache/root" | cut -f1))"
else
  say "making the arm64 sysroot in $cache (once; about a minute with a fast mirror)"
  [ "${as_root[0]:-}" != false ] || { say "need root (or sudo) to make the sysroot with mmdebstrap" >&2; exit 1; }
  sysroot="$cache/root"
  work="$cache.new"
  rm -rf "$work"
  mkdir -p "$work"
  # The host's own apt sources (one-line or deb822 files), for arm64.
  mapfile -t sources < <(host_apt_sources)
  [ ${#sources[@]} -gt 0 ] || { say "no apt sources in /etc/apt" >&2; exit 1; }
  suite=$(. /etc/os-release && echo "${VERSION_CODENAME:-bookworm}")
  include=$(list sysroot | paste -sd,)
  "${as_root[@]}" nice -n 19 mmdebstrap --quiet --variant=extract --architectures=arm64 --include="$include" \
    --skip=cleanup/apt/cache "$suite" "$work/root" "${sources[@]}"
  if [ ${#as_root[@]} -gt 0 ]; then "${as_root[@]}" chown -R "$(id -u):$(id -g)" "$work"; fi
  debs="$work/root/var/cache/apt/archives"
  say "unpacked $(ls "$debs"/*.deb | wc -l) packages"

  # Absolute symbolic links (libz.so -> /lib/aarch64-linux-gnu/libz.so.1.2.13) point at the
  # host: make them relative, inside the sysroot. /dev's and /proc's stay.
  fixed=0
  while IFS= read -r -d '' link; do
    target=$(readlink "$link")
    case "$target" in /proc/*|/dev/*) continue ;; esac
    ln -sfn "$(realpath -m --relative-to="$(dirname "$link")" "$work/root$target")" "$link"
    fixed=$((fixed + 1))
  done < <(find "$work/root" -type l -lname '/*' -print0)
  say "made $fixed absolute symbolic links relative"

  # What the maintainer scripts would have done that a build needs: the library
  # alternatives (libblas.so.3, liblapack.so.3), highest priority first. And, for
  # dpkg-shlibdeps, a package database beside the sysroot (admindir/): every package as
  # installed, its files' paths as they are here (under the sysroot, where dpkg-shlibdeps
  # finds the libraries), its symbols and shlibs files.
  admindir="$work/admindir"
  mkdir -p "$admindir/info" "$admindir/updates" "$admindir/triggers"
  printf 'amd64\narm64\n' >"$admindir/arch"
  echo 1 >"$admindir/info/format"  # the multiarch layout (pkg:arch.list)
  : >"$admindir/status"
  declare -A alt_path=() alt_prio=()
  control=$(mktemp -d)
  for deb in "$debs"/*.deb; do
    rm -rf "$control"/*
    dpkg-deb -e "$deb" "$control/c"
    # dpkg's file names: pkg:arch.list for Multi-Arch: same packages, pkg.list for the rest
    field() { sed -n "s/^$1: //p" "$control/c/control"; }
    pkg=$(field Package)
    [ "$(field Multi-Arch)" = same ] && key="$pkg:$(field Architecture)" || key=$pkg
    { sed -n '1p' "$control/c/control"; echo "Status: install ok installed"; sed '1d' "$control/c/control"; echo; } >>"$admindir/status"
    dpkg-deb --fsys-tarfile "$deb" | tar -t | sed -e 's|^\./|/|' -e 's|/$||' -e 's|^$|/.|' \
      | sed -e "1!s|^|$sysroot|" >"$admindir/info/$key.list"
    for f in symbols shlibs triggers; do
      [ -f "$control/c/$f" ] && cp "$control/c/$f" "$admindir/info/$key.$f"
    done
    if [ -f "$control/c/postinst" ] && grep -q 'update-alternatives' "$control/c/postinst"; then
      while read -r link name path prio; do
        case "$link" in */lib/*.so*) ;; *) continue ;; esac
        if [ -e "$work/root$path" ] && [ "${alt_prio[$link]:--1}" -lt "$prio" ]; then
          alt_path[$link]=$path; alt_prio[$link]=$prio
        fi
      done < <(sed -e ':a' -e '/\\$/{N;s/\\\n//;ba' -e '}' "$control/c/postinst" \
               | sed -n 's/.*update-alternatives --install[[:space:]]\+\([^[:space:]]\+\)[[:space:]]\+\([^[:space:]]\+\)[[:space:]]\+\([^[:space:]]\+\)[[:space:]]\+\([0-9]\+\).*/\1 \2 \3 \4/p')
    fi
  done
  rm -rf "$control"
  for link in "${!alt_path[@]}"; do
    ln -sfn "$(realpath -m --relative-to="$(dirname "$work/root$link")" "$work/root${alt_path[$link]}")" "$work/root$link"
    say "alternative: $link -> ${alt_path[$link]}"
  done
  rm -f "$debs"/*.deb
  echo "$stamp_text" >"$work/stamp"
  rm -rf "$cache"
  mv "$work" "$cache"
  took "making the sysroot ($(du -sh "$sysroot" | cut -f1))"
fi

$sysroot_only && exit 0

# 3. configure and build
config=(-G Ninja -DCMAKE_TOOLCHAIN_FILE="$here/aarch64.cmake" -DTOUCHSHELL_AARCH64_SYSROOT="$cache/root"
        -DCMAKE_BUILD_TYPE="${TOUCHSHELL_BUILD_TYPE:-RelWithDebInfo}" -DTOUCHSHELL_BENCHMARKS=OFF)
[ "${CI:-}" = "true" ] && config+=(-DTOUCHSHELL_WERROR=ON)
say "configuring $build"
cmake -S "$root" -B "$build" "${config[@]}" | grep -E 'hardware backend|touchshell [0-9]' || true
took "configuring"
say "building the daemon, the tool and the unit tests with $jobs jobs (nice 19)"
nice -n 19 cmake --build "$build" -j "$jobs"
took "building"
for f in firmware/app/touchshelld firmware/cli/touchshell; do
  say "$(file -b "$build/$f" | cut -d, -f1-2): $f"
done

# 4. the Debian package
if $package; then
  rm -rf "$build/package"
  cpack --config "$build/CPackConfig.cmake" -B "$build/package" >"$build/cpack.log" 2>&1 \
    || { cat "$build/cpack.log" >&2; say "cpack failed" >&2; exit 1; }
  deb=$(ls "$build"/package/*.deb)
  say "package: $deb ($(du -h "$deb" | cut -f1))"
  dpkg-deb -f "$deb" Package Version Architecture Depends | sed 's/^/  /'
  # As tests/package/check_package.sh does natively: arm64, the programs aarch64, and they
  # run (under qemu-aarch64) from the unpacked tree on the installed board.
  [ "$(dpkg-deb -f "$deb" Architecture)" = arm64 ] || { say "the package is not arm64" >&2; exit 1; }
  unpacked=$(mktemp -d)
  trap 'rm -rf "$unpacked"' EXIT
  dpkg-deb -x "$deb" "$unpacked"
  for f in usr/bin/touchshelld usr/bin/touchshell; do
    file -b "$unpacked/$f" | grep -q 'ARM aarch64' || { say "/$f in the package is not aarch64" >&2; exit 1; }
  done
  qemu-aarch64 -L "$cache/root" "$unpacked/usr/bin/touchshelld" --version >/dev/null
  qemu-aarch64 -L "$cache/root" "$unpacked/usr/bin/touchshell" board check "$unpacked/etc/touchshell/board.json" >/dev/null
  say "package checked: arm64, $(dpkg-deb -c "$deb" | wc -l) entries, the unpacked daemon and tool run under qemu-aarch64"
  took "packaging"
fi
say "done in $((SECONDS - start)) s"

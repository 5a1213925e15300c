#!/usr/bin/env bash
# Installs every build and test dependency of touchshell from Debian's packages.
# Idempotent: when everything in debian-packages.txt is already installed it only asks
# dpkg (well under a second) and touches nothing. Uses sudo only when not root.
#
# usage: toolchain/setup-host.sh [--list] [--fuzz | --aarch64]
#   --list     print the packages that would be installed, install nothing
#   --fuzz     also the fuzzer build's packages (debian-packages-fuzz.txt)
#   --aarch64  instead, the aarch64 cross build's host tools (debian-packages-arm64.txt's
#              [host] list; toolchain/cross-aarch64.sh runs this)
set -euo pipefail

here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
list_files=("$here/debian-packages.txt")
list_only=false
aarch64=false
for arg in "$@"; do
  case "$arg" in
    --list) list_only=true ;;
    --fuzz) list_files+=("$here/debian-packages-fuzz.txt") ;;
    --aarch64) aarch64=true ;;
    *) echo "setup-host: unknown option $arg (use --list, --fuzz, --aarch64)" >&2; exit 2 ;;
  esac
done

. "$here/apt-lists.sh"
wanted=()
if $aarch64; then
  mapfile -t wanted < <(package_list "$here/debian-packages-arm64.txt" host)
else
  for file in "${list_files[@]}"; do mapfile -t -O "${#wanted[@]}" wanted < <(package_list "$file"); done
fi

# One dpkg-query for the whole list keeps the all-present case fast.
declare -A installed=()
while read -r name state; do
  [ "$state" = "installed" ] && installed["${name%%:*}"]=1
done < <(dpkg-query -W -f='${Package} ${db:Status-Status}\n' "${wanted[@]}" 2>/dev/null || true)
missing=()
for pkg in "${wanted[@]}"; do
  [ -n "${installed[$pkg]:-}" ] || missing+=("$pkg")
done

if $list_only; then
  printf '%s\n' "${missing[@]}"
  exit 0
fi

# npm: bundled with some builds of the nodejs package (then Debian's npm package would fight
# it), a package of its own in Debian's.
if ! $aarch64 && ! command -v npm >/dev/null 2>&1 && ! printf '%s\n' "${missing[@]}" | grep -qx npm; then
  missing+=(npm)
fi

if [ ${#missing[@]} -eq 0 ]; then
  echo "setup-host: all ${#wanted[@]} Debian packages present"
  exit 0
fi

if [ "$(id -u)" -eq 0 ]; then
  as_root=()
elif command -v sudo >/dev/null 2>&1; then
  as_root=(sudo)
else
  echo "setup-host: need root to install ${missing[*]}, and sudo is not installed" >&2
  exit 1
fi

echo "setup-host: installing ${#missing[@]} Debian packages: ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
"${as_root[@]}" apt-get update -q
"${as_root[@]}" apt-get install -y -q --no-install-recommends "${missing[@]}"
echo "setup-host: done"

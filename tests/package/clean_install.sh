#!/usr/bin/env bash
# Installs the .deb on a clean Debian 12 system, the way a user would, and checks it there:
# a fresh minimal bookworm tree made by mmdebstrap from the host's apt sources, `apt-get
# install ./touchshell_*.deb` inside it (apt fetches the dependencies), then the installed
# unit through `systemd-analyze verify`, the gpio group, the unit enabled, the installed
# board through `touchshell board check`, and the installed daemon for a few seconds on the
# installed board. Outside CI: it needs root (chroot) and the package registry, and takes a
# few minutes.
#
#   tests/package/clean_install.sh PATH/TO/touchshell_VERSION_ARCH.deb [WORK_DIR]
set -euo pipefail
fail() { echo "clean_install: FAILED: $*" >&2; exit 1; }
deb=$(readlink -f "${1:?usage: $0 touchshell_VERSION_ARCH.deb [WORK_DIR]}")
work=${2:-$(mktemp -d /tmp/touchshell-clean-XXXXXX)}
[ "$(id -u)" = 0 ] || { echo "$0: needs root (it chroots into the clean system)" >&2; exit 2; }
command -v mmdebstrap > /dev/null || apt-get install -y -qq mmdebstrap > /dev/null
. "$(dirname "$(readlink -f "${BASH_SOURCE[0]}")")/../../toolchain/apt-lists.sh"
mapfile -t sources < <(host_apt_sources)
root="$work/root"
start=$(date +%s)
echo "clean_install: a minimal bookworm in $root"
rm -rf "$root"
mkdir -p "$work"
mmdebstrap --quiet --variant=apt bookworm "$root" "${sources[@]}"
cp "$deb" "$root/tmp/"
mount --bind /proc "$root/proc"
trap 'umount "$root/proc" 2> /dev/null || true' EXIT
in_root() { chroot "$root" env DEBIAN_FRONTEND=noninteractive "$@"; }
in_root apt-get update -qq  # mmdebstrap leaves no package lists behind
echo "clean_install: apt-get install ./$(basename "$deb")"
in_root apt-get install -y -qq "/tmp/$(basename "$deb")" > "$work/apt.log" 2>&1 || { tail -30 "$work/apt.log"; exit 1; }
echo "clean_install: $(grep -c '^Setting up' "$work/apt.log") packages set up"
in_root dpkg -s touchshell | grep -E '^(Status|Version|Architecture):'
in_root systemd-analyze verify /lib/systemd/system/touchshelld.service
echo "clean_install: systemd-analyze verify: ok"
# (`a && b` never stops a set -e script: each check fails out itself.)
in_root getent group gpio > /dev/null || fail "no gpio group (sysusers.d/touchshell.conf)"
echo "clean_install: the gpio group exists (sysusers.d)"
in_root test -L /etc/systemd/system/multi-user.target.wants/touchshelld.service || fail "touchshelld is not enabled for multi-user.target"
echo "clean_install: enabled for multi-user.target"
in_root touchshell board check /etc/touchshell/board.json
in_root touchshelld --help > /dev/null
# The installed daemon on the installed (sim) board, for a few seconds.
in_root touchshelld --board /etc/touchshell/board.json --state-dir /tmp/state --no-web --run-for 8 \
  --first-boot-calibration false > "$work/daemon.log" 2>&1 || { tail -20 "$work/daemon.log"; exit 1; }
grep -q "stopped cleanly" "$work/daemon.log" || { tail -20 "$work/daemon.log"; fail "the installed daemon did not stop cleanly"; }
echo "clean_install: the installed daemon ran and stopped cleanly"
echo "clean_install: passed in $(( $(date +%s) - start )) s"

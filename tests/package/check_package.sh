#!/usr/bin/env bash
# The Debian package: CPack makes it from the build, its files are where DESIGN.md and the
# unit expect them, the installed board is valid, the daemon and the tool run from the
# unpacked tree, and systemd-analyze verify passes on the installed unit.
#
#   tests/package/check_package.sh BUILD_DIR
set -euo pipefail
build=$(cd "$1" && pwd)
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
fail() { echo "package: $*" >&2; exit 1; }

cpack --config "$build/CPackConfig.cmake" -B "$work/out" >"$work/cpack.log" 2>&1 || { cat "$work/cpack.log" >&2; fail "cpack failed"; }
deb=$(ls "$work"/out/*.deb 2>/dev/null | head -1)
[ -n "$deb" ] || fail "cpack made no .deb (see above)"
echo "package: $(basename "$deb"), $(du -h "$deb" | cut -f1)"
info=$(dpkg-deb --info "$deb")
arch=$(dpkg --print-architecture)
grep -q "Architecture: $arch" <<<"$info" || fail "not built for $arch:\n$info"
depends=$(sed -n 's/^ Depends: //p' <<<"$info")
for needed in libopencv libsqlite3 libsodium libmicrohttpd libjemalloc libespeak-ng libsystemd espeak-ng-data; do
  grep -q "$needed" <<<"$depends" || fail "Depends lacks $needed: $depends"
done
# The listing first: `grep -q` stops reading early, and under pipefail tar's SIGPIPE would
# fail the check at random.
control=$(dpkg-deb --ctrl-tarfile "$deb" | tar -t)
for script in postinst prerm conffiles; do
  grep -q "$script" <<<"$control" || fail "no $script in the control files"
done

root="$work/root"
dpkg-deb -x "$deb" "$root"
for f in usr/bin/touchshelld usr/bin/touchshell usr/share/touchshell/web/index.html usr/share/touchshell/web/app.js \
         usr/share/touchshell/boards/sim/board.json etc/touchshell/board.json lib/systemd/system/touchshelld.service usr/lib/sysusers.d/touchshell.conf lib/udev/rules.d/60-touchshell-gpio.rules \
         usr/share/doc/touchshell/api.md; do
  [ -e "$root/$f" ] || fail "missing /$f"
done
# The panel's modules (app.js imports them): each one in the source tree is installed.
source_web="$(cd "$(dirname "$0")/../../web" && pwd)"
for m in $(cd "$source_web" && ls panel/*.js); do
  [ -e "$root/usr/share/touchshell/web/$m" ] || fail "missing /usr/share/touchshell/web/$m (a module of the panel)"
done
# The case library: every shipped case installed, and each reads as the appliance reads it.
for c in $(cd "$source_web/../cases" && ls *.json); do
  [ -e "$root/usr/share/touchshell/cases/$c" ] || fail "missing /usr/share/touchshell/cases/$c (a shipped case)"
done
"$root/usr/bin/touchshell" case check "$root"/usr/share/touchshell/cases/*.json >/dev/null || fail "an installed case does not pass case check"
grep -q '"directory": "/var/lib/touchshell"' "$root/etc/touchshell/board.json" || fail "/etc/touchshell/board.json does not keep its store in /var/lib/touchshell"
grep -q '"device": "/var/lib/touchshell/audio"' "$root/etc/touchshell/board.json" || fail "/etc/touchshell/board.json does not write its audio under /var/lib/touchshell (the unit lets it write nowhere else)"
"$root/usr/bin/touchshell" board check "$root/etc/touchshell/board.json" >/dev/null || fail "the installed board does not pass board check"
"$root/usr/bin/touchshelld" --version >/dev/null || fail "the installed daemon does not run"
# The unit as installed, its ExecStart pointed at the unpacked daemon (verify checks that the
# program exists; --root would need a whole system's units in the tree).
mkdir -p "$work/units"
sed "s|/usr/bin/touchshelld|$root/usr/bin/touchshelld|" "$root/lib/systemd/system/touchshelld.service" >"$work/units/touchshelld.service"
systemd-analyze verify "$work/units/touchshelld.service" || fail "systemd-analyze verify failed on the installed unit"
echo "package: ok"

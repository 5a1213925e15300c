# Sourced by the scripts that read the project's package lists or the host's apt sources
# (setup-host.sh, cross-aarch64.sh, tests/package/clean_install.sh), so that they read them
# the same way.

# The package names in a list file, one a line: comments and blank lines dropped; with a
# SECTION, only the lines under its "[SECTION]" header.
package_list() {
  local file=$1 section=${2:-}
  if [ -n "$section" ]; then
    sed -n "/^\[$section\]/,/^\[/p" "$file" | sed -e '/^\[/d' -e 's/#.*//' -e 's/[[:space:]]//g' | grep -v '^$'
  else
    sed -e 's/#.*//' -e 's/[[:space:]]//g' "$file" | grep -v '^$'
  fi
}

# The host's apt source files (one-line or deb822) that name a repository, one a line, for
# mmdebstrap.
host_apt_sources() {
  local f
  for f in /etc/apt/sources.list /etc/apt/sources.list.d/*.list /etc/apt/sources.list.d/*.sources; do
    if [ -f "$f" ] && grep -qE '^[[:space:]]*(deb |URIs:)' "$f"; then echo "$f"; fi
  done
}

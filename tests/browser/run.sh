#!/bin/sh
# Runs one of the control panel's browser tests with node's test runner: panel.test.mjs
# (the default) or the one named (https.test.mjs).
# Needs TOUCHSHELLD and TOUCHSHELL_SOURCE_DIR (see panel.test.mjs), node, npm and chromium.
set -eu
here=$(cd "$(dirname "$0")" && pwd)
cd "$here"
# Install playwright-core from package-lock.json when node_modules is missing or older than the lock.
if [ ! -f node_modules/playwright-core/package.json ] || [ ! -f node_modules/.package-lock.json ] \
   || [ package-lock.json -nt node_modules/.package-lock.json ]; then
  npm ci --no-audit --no-fund
fi
exec node --test --test-reporter=spec "${1:-panel.test.mjs}"

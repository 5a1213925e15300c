#!/bin/sh
# Runs the control panel's browser tests (panel.test.mjs) with node's test runner.
# Needs TOUCHSHELLD and TOUCHSHELL_SOURCE_DIR (see panel.test.mjs), node, npm and chromium.
set -eu
here=$(cd "$(dirname "$0")" && pwd)
cd "$here"
# Install playwright-core from package-lock.json when node_modules is missing or older than the lock.
if [ ! -f node_modules/playwright-core/package.json ] || [ ! -f node_modules/.package-lock.json ] \
   || [ package-lock.json -nt node_modules/.package-lock.json ]; then
  npm ci --no-audit --no-fund
fi
exec node --test --test-reporter=spec panel.test.mjs

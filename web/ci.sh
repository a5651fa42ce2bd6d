#!/usr/bin/env bash
# Browser CI step: installs what the web build and the browser test need (only what is
# missing), builds dist/ and runs the headless-Chromium test. Called from .ci/run.
#
# Installs (pinned): rustup target wasm32-unknown-unknown, wasm-bindgen-cli 0.2.130 (cargo,
# ≈3 min the first time), Debian's chromium (apt), playwright-core 1.65.2 and binaryen 132.0.0
# (its wasm-opt, for web/build.sh) (npm ci in web/test).
# With the tools present it takes the wasm build (web/build.sh: the wasm dependencies clean,
# then ≈2–2.5 min of LTO and ≈1.5 min of wasm-opt on 2 cores, also when only this crate
# changed) plus ≈1–1.5 min of test (≈10 s of it the frame-rate drag).
set -euo pipefail

WASM_BINDGEN_VERSION=0.2.130   # = the wasm-bindgen pin in Cargo.toml and web/build.sh

cd "$(dirname "${BASH_SOURCE[0]}")/.."

if ! rustup target list --installed | grep -qx wasm32-unknown-unknown; then
  rustup target add wasm32-unknown-unknown
fi

if ! wasm-bindgen --version 2>/dev/null | grep -qx "wasm-bindgen $WASM_BINDGEN_VERSION"; then
  # Without --locked: the locked build fails on this toolchain (see shared/TECH-NOTES.md).
  cargo install wasm-bindgen-cli --version "$WASM_BINDGEN_VERSION" --force
fi

CHROMIUM=${CHROMIUM:-/usr/bin/chromium}

# Chromium (apt), playwright-core and binaryen (npm): network- and disk-bound, so .ci/run starts them
# (`bash web/ci.sh --deps`) beside the CPU-bound lints.
browser_deps() {
  if [ ! -x "$CHROMIUM" ]; then
    SUDO=""
    [ "$(id -u)" = 0 ] || SUDO=sudo
    $SUDO apt-get update
    DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y --no-install-recommends chromium
  fi

  (
    cd web/test
    versions() {
      node -p "const d = require('./package.json').dependencies; Object.keys(d).sort().map((n) => {
        if ('$1' === 'want') return n + '@' + d[n];
        try { return n + '@' + require('./node_modules/' + n + '/package.json').version } catch { return n + '@-' }
      }).join(' ')"
    }
    if [ "$(versions want)" != "$(versions have)" ]; then
      npm ci --no-audit --no-fund
    fi
  )
}

browser_deps
if [ "${1:-}" = "--deps" ]; then
  exit 0
fi

bash web/build.sh
CHROMIUM="$CHROMIUM" timeout 600 node web/test/browser-test.mjs

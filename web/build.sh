#!/usr/bin/env bash
# Builds the browser version of aeroservo into dist/ (index.html, main.js, app.js, app_bg.wasm).
#
#   bash web/build.sh            # release build into dist/
#   DIST=out bash web/build.sh   # another output folder
#
# Needs: the wasm32-unknown-unknown rustup target and wasm-bindgen-cli at exactly the version
# of the wasm-bindgen crate pinned in Cargo.toml (web/ci.sh installs both).
# The result is a static folder: serve it from any static host (no server logic), or locally
# with `bash web/serve.sh`.
set -euo pipefail

WASM_BINDGEN_VERSION=0.2.130   # keep equal to `wasm-bindgen = "=…"` in Cargo.toml

cd "$(dirname "${BASH_SOURCE[0]}")/.."
DIST=${DIST:-dist}
TARGET_DIR=${CARGO_TARGET_DIR:-target}

if ! command -v wasm-bindgen >/dev/null; then
  echo "web/build.sh: wasm-bindgen not found; install it with" >&2
  echo "  cargo install wasm-bindgen-cli --version $WASM_BINDGEN_VERSION" >&2
  exit 1
fi
have=$(wasm-bindgen --version | awk '{print $2}')
if [ "$have" != "$WASM_BINDGEN_VERSION" ]; then
  echo "web/build.sh: wasm-bindgen $have found, $WASM_BINDGEN_VERSION needed:" >&2
  echo "  cargo install wasm-bindgen-cli --version $WASM_BINDGEN_VERSION --force" >&2
  exit 1
fi

# The lib as a cdylib for the browser only (Cargo.toml keeps the lib an rlib, so native builds
# don't link an extra shared library).
t0=$(date +%s)
cargo rustc --lib --release --target wasm32-unknown-unknown --crate-type cdylib
t1=$(date +%s)
wasm="$TARGET_DIR/wasm32-unknown-unknown/release/aeroservo.wasm"

tmp="$DIST.tmp"
rm -rf "$tmp"
mkdir -p "$tmp"
wasm-bindgen --target web --no-typescript --out-dir "$tmp" --out-name app "$wasm"
cp web/index.html web/main.js "$tmp/"
rm -rf "$DIST"
mv "$tmp" "$DIST"

raw=$(stat -c %s "$DIST/app_bg.wasm")
gz=$(gzip -9 -c "$DIST/app_bg.wasm" | wc -c)
echo "web/build.sh: $DIST/ ready (cargo $((t1 - t0)) s): app_bg.wasm $raw bytes, gzip -9 $gz bytes"

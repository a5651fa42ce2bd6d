#!/usr/bin/env bash
# Builds the browser version of aeroservo into dist/ (index.html, main.js, favicon.svg, app.js,
# app_bg.wasm).
#
#   bash web/build.sh                 # size-optimised build into dist/
#   DIST=out bash web/build.sh        # another output folder
#   WASM_OPT_LEVEL=-O2 bash web/build.sh   # another wasm-opt level (0: no wasm-opt)
#   PROFILE=release WASM_OPT_LEVEL=0 MAX_GZIP_BYTES=9999999 bash web/build.sh
#                                     # quick local build (no LTO, no wasm-opt; over budget)
#
# Time here (2 cores): the LTO link of the wasm-release profile ≈2–2.5 min even when only
# this crate changed, wasm-opt -Oz ≈1.5 min.
# Steps: cargo's `wasm-release` profile (Cargo.toml: opt-level "s", LTO, one codegen unit;
# the native release profile is not touched), wasm-bindgen, then binaryen's wasm-opt -Oz
# (npm's `binaryen`, pinned in web/test/package.json; Debian's binaryen 108 breaks the module).
# Prints the raw and gzip -9 sizes and fails when the gzip size is over MAX_GZIP_BYTES
# (default 2.5 MB).
#
# Needs: the wasm32-unknown-unknown rustup target, wasm-bindgen-cli at exactly the version
# of the wasm-bindgen crate pinned in Cargo.toml, and wasm-opt (web/ci.sh --deps installs all
# three; WASM_OPT=path picks another wasm-opt).
# The result is a static folder: serve it from any static host (no server logic), or locally
# with `bash web/serve.sh`.
set -euo pipefail

WASM_BINDGEN_VERSION=0.2.130   # keep equal to `wasm-bindgen = "=…"` in Cargo.toml
WASM_OPT_VERSION=132           # keep equal to `binaryen` in web/test/package.json

cd "$(dirname "${BASH_SOURCE[0]}")/.."
DIST=${DIST:-dist}
TARGET_DIR=${CARGO_TARGET_DIR:-target}
PROFILE=${PROFILE:-wasm-release}
WASM_OPT=${WASM_OPT:-web/test/node_modules/.bin/wasm-opt}
WASM_OPT_LEVEL=${WASM_OPT_LEVEL:--Oz}
MAX_GZIP_BYTES=${MAX_GZIP_BYTES:-2500000}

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
if [ "$WASM_OPT_LEVEL" != 0 ]; then
  if ! "$WASM_OPT" --version 2>/dev/null | grep -q "version $WASM_OPT_VERSION\b"; then
    echo "web/build.sh: wasm-opt $WASM_OPT_VERSION not found at $WASM_OPT; install it with" >&2
    echo "  bash web/ci.sh --deps     (npm ci in web/test: binaryen@$WASM_OPT_VERSION.0.0)" >&2
    exit 1
  fi
fi

# The lib as a cdylib for the browser only (Cargo.toml keeps the lib an rlib, so native builds
# don't link an extra shared library).
t0=$(date +%s)
cargo rustc --locked --lib --profile "$PROFILE" --target wasm32-unknown-unknown --crate-type cdylib
t1=$(date +%s)
wasm="$TARGET_DIR/wasm32-unknown-unknown/$PROFILE/aeroservo.wasm"

tmp="$DIST.tmp"
rm -rf "$tmp"
mkdir -p "$tmp"
wasm-bindgen --target web --no-typescript --out-dir "$tmp" --out-name app "$wasm"
sizes() { echo "$(stat -c %s "$1") bytes raw, $(gzip -9 -c "$1" | wc -c) bytes gzip -9"; }
echo "web/build.sh: after wasm-bindgen: $(sizes "$tmp/app_bg.wasm")"
t2=$(date +%s)
if [ "$WASM_OPT_LEVEL" != 0 ]; then
  # The features rustc enables for wasm32-unknown-unknown (wasm-opt must accept them all).
  "$WASM_OPT" "$WASM_OPT_LEVEL" \
    --enable-bulk-memory --enable-bulk-memory-opt --enable-nontrapping-float-to-int \
    --enable-sign-ext --enable-mutable-globals --enable-reference-types --enable-multivalue \
    --enable-call-indirect-overlong \
    -o "$tmp/app_bg.opt.wasm" "$tmp/app_bg.wasm"
  mv "$tmp/app_bg.opt.wasm" "$tmp/app_bg.wasm"
fi
t3=$(date +%s)
cp web/index.html web/main.js web/favicon.svg "$tmp/"
rm -rf "$DIST"
mv "$tmp" "$DIST"

raw=$(stat -c %s "$DIST/app_bg.wasm")
gz=$(gzip -9 -c "$DIST/app_bg.wasm" | wc -c)
echo "web/build.sh: $DIST/ ready (cargo $((t1 - t0)) s, wasm-opt $WASM_OPT_LEVEL $((t3 - t2)) s):" \
  "app_bg.wasm $raw bytes raw, $gz bytes gzip -9"
if [ "$gz" -gt "$MAX_GZIP_BYTES" ]; then
  echo "web/build.sh: app_bg.wasm is $gz bytes gzipped, over the $MAX_GZIP_BYTES-byte budget" >&2
  exit 1
fi

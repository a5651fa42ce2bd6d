#!/usr/bin/env bash
# The test command of the README: set-up, then every test (unit, reference, property,
# kittest UI snapshots on lavapipe, CLI, GPU-vs-CPU agreement, and the browser test).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
export XDG_RUNTIME_DIR=/tmp/xdg-aeroservo
cargo test --locked --all-targets
if [ -f web/ci.sh ] && [ "${AEROSERVO_SKIP_WEB:-0}" != "1" ]; then
  bash web/ci.sh
fi

#!/usr/bin/env bash
# The run command of the README: set-up, then the studio. With a display it opens the app;
# headless (no DISPLAY/WAYLAND_DISPLAY) it does the main job: the report and PNG snapshots
# of every view into ./aeroservo-out. Extra arguments are passed to `aeroservo`.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
export XDG_RUNTIME_DIR=/tmp/xdg-aeroservo
cargo build --release --locked --bin aeroservo
bin=target/release/aeroservo
if [ $# -gt 0 ]; then
  exec "$bin" "$@"
elif [ -n "${DISPLAY:-}${WAYLAND_DISPLAY:-}" ]; then
  exec "$bin" gui
else
  "$bin" report
  "$bin" snapshot --view all --out aeroservo-out
  echo "PNG snapshots of every view written to aeroservo-out/"
fi

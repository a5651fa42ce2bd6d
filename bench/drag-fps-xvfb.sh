#!/usr/bin/env bash
# Frames/s of the studio's own window while the k22 slider is dragged (issue #13 point 6), on
# the path a user runs: `aeroservo gui` in an X window (Xvfb), eframe's wgpu renderer on
# whatever Vulkan driver there is (lavapipe on a machine without a GPU), the background
# worker recomputing, the pointer driven by xdotool. The app writes the time of every frame
# (`--frame-log`); frames/s = frames ended while the pointer moved / the drag's wall time.
#
# Needs: Xvfb, xdotool (apt: xvfb xdotool; x11-apps for SHOT's xwd), a release build (BIN, default
# target/release/aeroservo). Usage: bench/drag-fps-xvfb.sh [runs] — prints one line per run.
# The k22 slider's track is where the 1400×860 layout puts it (x 8–108, y 142–162 px in the
# window; tests/app_interaction.rs finds it the same way through AccessKit): 60 moves across
# 80 px of it, one every MOVE_S seconds (default 0.016, a 60 Hz mouse). APP_ARGS: more `gui`
# flags (e.g. APP_ARGS="--model assets/models/elastic_transport_96.toml").
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
BIN=${BIN:-target/release/aeroservo}
RUNS=${1:-3}
MOVE_S=${MOVE_S:-0.016}
DISPLAY_NR=${DISPLAY_NR:-77}
for tool in Xvfb xdotool; do
  command -v "$tool" >/dev/null || { echo "drag-fps-xvfb: needs $tool (apt install xvfb xdotool)" >&2; exit 2; }
done
[ -x "$BIN" ] || { echo "drag-fps-xvfb: no $BIN (cargo build --release)" >&2; exit 2; }

# A server of an earlier run may still be going away.
for _ in $(seq 50); do [ -e "/tmp/.X$DISPLAY_NR-lock" ] || break; sleep 0.1; done
Xvfb ":$DISPLAY_NR" -screen 0 1600x1000x24 -nolisten tcp >/dev/null 2>&1 &
XVFB=$!
work=$(mktemp -d)
trap 'kill $XVFB 2>/dev/null || true; wait $XVFB 2>/dev/null || true; rm -rf "$work"' EXIT
export DISPLAY=":$DISPLAY_NR"
for _ in $(seq 50); do xdotool getmouselocation >/dev/null 2>&1 && break; sleep 0.1; done

now_ms() { date +%s%3N; }
for run in $(seq "$RUNS"); do
  log="$work/frames-$run.txt"
  # A fresh design each run (no autosaved one from an earlier run).
  # shellcheck disable=SC2086 # APP_ARGS: more `gui` flags, e.g. "--model FILE"
  XDG_DATA_HOME="$work/data-$run" "$BIN" gui --frame-log "$log" ${APP_ARGS:-} >"$work/app-$run.txt" 2>&1 &
  app=$!
  wid=$(xdotool search --sync --onlyvisible --name 'aeroservo' | head -1)
  # Wait until the app is idle (no frame for 1.5 s): the first design computed and drawn.
  for _ in $(seq 120); do
    sleep 0.5
    [ -s "$log" ] || continue
    last=$(tail -1 "$log" | cut -d. -f1)
    [ $(( $(now_ms) - last )) -gt 1500 ] && break
  done
  eval "$(xdotool getwindowgeometry --shell "$wid")"
  y=$((Y + 152))
  x_at() { echo $((X + 8 + 10 + $1 * 80 / 60)); }
  moves=()
  for k in $(seq 60); do moves+=(mousemove "$(x_at "$k")" "$y" sleep "$MOVE_S"); done
  xdotool mousemove "$(x_at 0)" "$y" sleep 0.3 mousedown 1 sleep 0.3
  t0=$(now_ms)
  xdotool "${moves[@]}"
  t1=$(now_ms)
  xdotool mouseup 1
  sleep 1.5
  # SHOT=DIR: the window after the release (XWD), to check that the drag moved k22.
  [ -n "${SHOT:-}" ] && mkdir -p "$SHOT" && xwd -id "$wid" -silent >"$SHOT/drag-$run.xwd"
  kill "$app" 2>/dev/null || true
  wait "$app" 2>/dev/null || true
  awk -v t0="$t0" -v t1="$t1" -v run="$run" '
    $1 >= t0 && $1 <= t1 { n++ }
    END { dt = (t1 - t0) / 1000; printf "drag-fps-xvfb run %d: %.1f frames/s (%d frames in %.2f s of dragging, 60 pointer moves)\n", run, n / dt, n, dt }
  ' "$log"
done

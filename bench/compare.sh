#!/usr/bin/env bash
# Runs the python-control workload and `aeroservo bench --json` on this machine, one after the
# other, and prints both medians and their ratio.
#
# Usage: bench/compare.sh [UPDATES_PY] [UPDATES_RS]
#   PYTHON      python with numpy, scipy and control (default: /work/venv/bin/python, else
#               /tmp/pcvenv/bin/python, else python3)
#   WORKLOAD    the python script (default: ../shared/bench/python_control_workload.py)
#   AEROSERVO   the binary (default: target/release/aeroservo, built if missing)
# Setup once: python3 -m venv /tmp/pcvenv && /tmp/pcvenv/bin/pip install numpy scipy control
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
n_py="${1:-20}"
n_rs="${2:-500}"
py="${PYTHON:-}"
if [[ -z "$py" ]]; then
  if [[ -x /work/venv/bin/python ]]; then py=/work/venv/bin/python
  elif [[ -x /tmp/pcvenv/bin/python ]]; then py=/tmp/pcvenv/bin/python; else py=python3; fi
fi
workload="${WORKLOAD:-$root/../shared/bench/python_control_workload.py}"
bin="${AEROSERVO:-$root/target/release/aeroservo}"
if [[ ! -x "$bin" ]]; then
  cargo build --release --bin aeroservo >&2
fi
# numpy's own BLAS settings, not the ones this environment may export for other tools.
py_json="$(env -u OPENBLAS_CORETYPE -u OPENBLAS_L2_SIZE "$py" "$workload" --updates "$n_py")"
rs_json="$("$bin" bench --updates "$n_rs" --json)"
echo "$py_json"
echo "$rs_json"
"$py" - "$py_json" "$rs_json" <<'PY'
import json, sys
p, r = json.loads(sys.argv[1]), json.loads(sys.argv[2])
tp, tr, ts = p["update_s_median"], r["update_s_median"], r["slider_update_s_median"]
mp, mr = p["update_s_min"], r["update_s_min"]
print(f"python-control: median {tp*1e3:.2f} ms, min {mp*1e3:.2f} ms")
print(f"aeroservo full update (a fresh Pipeline, everything recomputed, as the script): median {tr*1e3:.4f} ms, min {mr*1e3:.4f} ms")
print(f"aeroservo slider update (only what the moved slider changes): median {ts*1e3:.4f} ms")
print(f"ratio full update, median/median: {tp/tr:.0f}x   min/min: {mp/mr:.0f}x   (target >= 300x)")
print(f"ratio slider update, python median / slider median: {tp/ts:.0f}x")
for key, label in [("slider_update_s_median_by_slider", "script grids"),
                   ("app_slider_update_s_median_by_slider", "the app's grids and steps")]:
    if key in r:
        per = ", ".join(f"{k} {v*1e3:.3f} ms ({tp/v:.0f}x)" for k, v in r[key].items())
        print(f"slider update through Pipeline::update per slider, {label}: {per}")
if "update_with_riccati_rho_locus_s_median" in r:
    tw = r["update_with_riccati_rho_locus_s_median"]
    print(f"reference: with the rho locus by 100 Riccati solves (the script's method) a full update takes {tw*1e3:.4f} ms: {tp/tw:.0f}x")
PY

#!/usr/bin/env bash
# Saves or checks `aeroservo report --json` for a fixed set of cases (the paper's model with
# each --design, other gains, the derivative model's Eqs. 37–38, and every model under
# tests/models and assets/models that reports), number by number to 1e-12 relative
# (bench/compare_json.py).
#
# Usage: bench/compare-report.sh save DIR     # writes DIR/report_*.json with the binary
#        bench/compare-report.sh check DIR    # recomputes each case DIR holds and compares
#   AEROSERVO   the binary (default: target/release/aeroservo)
#   PYTHON      python 3 (default: /work/venv/bin/python if present, else python3)
#   TOL         relative tolerance (default 1e-12)
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root"
mode="${1:?save or check}"
dir="${2:?directory}"
bin="${AEROSERVO:-$root/target/release/aeroservo}"
py="${PYTHON:-}"
if [[ -z "$py" ]]; then
  if [[ -x /work/venv/bin/python ]]; then py=/work/venv/bin/python; else py=python3; fi
fi
tol="${TOL:-1e-12}"
mkdir -p "$dir"
cases=()
for d in classical model-following both; do cases+=("$d|--design $d"); done
cases+=("other_gains_both|--design both --k22 0.1 --kcf -1 --k11 -0.08 --p 0.5 --rho 5 --ltr-q 100")
cases+=("derivatives_both|--design both --model assets/models/elastic_transport_derivatives.toml")
for f in tests/models/*.toml assets/models/elastic_transport_96.toml; do
  n="$(basename "$f" .toml)"
  for d in classical model-following both; do cases+=("m_${n}_$d|--design $d --model $f"); done
done
fail=0
checked=0
for c in "${cases[@]}"; do
  name="${c%%|*}"
  args="${c#*|}"
  out="$dir/report_$name.json"
  if [[ "$mode" == save ]]; then
    # shellcheck disable=SC2086
    "$bin" report --json $args >"$out" 2>/dev/null || rm -f "$out"
  else
    [[ -f "$out" ]] || continue
    tmp="$(mktemp)"
    # shellcheck disable=SC2086
    if ! "$bin" report --json $args >"$tmp" 2>/dev/null; then
      echo "FAILED: report $args"
      fail=1
    elif ! "$py" bench/compare_json.py "$out" "$tmp" "$tol"; then
      fail=1
    fi
    rm -f "$tmp"
    checked=$((checked + 1))
  fi
done
if [[ "$mode" == check ]]; then
  echo "$checked cases checked against $dir: $([[ $fail == 0 ]] && echo all within "$tol" || echo DIFFERENCES)"
fi
exit "$fail"

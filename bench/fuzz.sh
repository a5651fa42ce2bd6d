#!/usr/bin/env bash
# The fuzz run of issue #11: tests/fuzz.rs in release with CASES cases (default 100 000),
# model-file text mutations and design inputs, each case on its own thread with a time limit,
# asserting "refused with a message, or a design whose numbers agree with a second path".
#
# Usage (repository root): [CASES=100000] [SEED=...] [SECONDS_BUDGET=...] bash bench/fuzz.sh
# (SECONDS_BUDGET stops the workers after that many seconds; the count reached is printed.)
# On a loaded 2-core machine a design case takes ≈ 0.1–0.2 s (the certified robustness sweeps);
# most mutated texts are refused in microseconds.
# Prints the tally line ("fuzz: N cases in T s ...: R refused ..., D designed ..., F findings")
# and the first findings, if any; exits non-zero when there are findings.
set -euo pipefail
cases="${CASES:-100000}"
seed="${SEED:-1592634992}"
AEROSERVO_FUZZ_CASES="$cases" AEROSERVO_FUZZ_SEED="$seed" \
  AEROSERVO_FUZZ_SECONDS="${SECONDS_BUDGET:-}" \
  cargo test --release --locked --test fuzz -- --nocapture fuzz_model_text_and_design_inputs

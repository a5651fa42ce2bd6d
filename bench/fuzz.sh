#!/usr/bin/env bash
# The fuzz run of issue #11: tests/fuzz.rs in release with CASES cases (default 100 000),
# model-file text mutations and design inputs, each case on its own thread with a time limit,
# asserting "refused with a message, or a design whose numbers agree with a second path".
#
# Usage (repository root): [CASES=100000] [SEED=...] bash bench/fuzz.sh
# Prints the tally line ("fuzz: N cases in T s ...: R refused ..., D designed ..., F findings")
# and the first findings, if any; exits non-zero when there are findings.
set -euo pipefail
cases="${CASES:-100000}"
seed="${SEED:-1592634992}"
AEROSERVO_FUZZ_CASES="$cases" AEROSERVO_FUZZ_SEED="$seed" \
  cargo test --release --locked --test fuzz -- --nocapture fuzz_model_text_and_design_inputs

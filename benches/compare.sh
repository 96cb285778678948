#!/usr/bin/env bash
# Runs skincal's speed benches and reference implementations (Pillow, numpy,
# scikit-learn, installed from PyPI into a throwaway virtual environment) in
# one run on this machine, and prints the ratios as a Markdown table (the
# figures in docs/benchmarks.md come from it).
#
#   benches/compare.sh
#
# Needs python3 with venv and network access to PyPI; builds the benches
# (after a release build this reuses every dependency).
set -euo pipefail
cd "$(dirname "$0")/.."
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

echo "== reference environment (numpy, Pillow, scikit-learn) in $work/venv" >&2
python3 -m venv "$work/venv"
"$work/venv/bin/pip" install --quiet numpy==2.2.6 pillow==11.3.0 scikit-learn==1.6.1

for bench in halftone pigment fit; do
    echo "== cargo bench --bench $bench" >&2
    cargo bench --locked --bench "$bench" | tee "$work/$bench.txt" >&2
done

echo "== reference timings" >&2
"$work/venv/bin/python" benches/compare.py "$work/halftone.txt" "$work/pigment.txt" "$work/fit.txt"

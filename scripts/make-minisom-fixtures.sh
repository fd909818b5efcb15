#!/usr/bin/env bash
# Regenerates crates/brains/tests/data/minisom/ with MiniSom 2.3.6 (needs Python, numpy and
# `pip install minisom==2.3.6`) and scripts/minisom_bench.py. The Rust tests read only the
# committed files; this script is for whoever changes the fixtures.
set -euo pipefail
here=$(cd "$(dirname "$0")/.." && pwd)
bench=${MINISOM_BENCH:-$here/scripts/minisom_bench.py}
out=$here/crates/brains/tests/data/minisom
work=$(mktemp -d)
cd "$work"
python3 "$bench" --make-arm2 400 --save-csv arm2.csv --no-train >/dev/null
echo "case,quantization_error,topographic_error,te_4,te_8,msqe" > expected.csv
for topo in rectangular hexagonal; do
  for dec in asym lin; do
    if [ "$dec" = asym ]; then d=(--decay asymptotic_decay); else d=(--decay linear_decay_to_zero --sigma-decay linear_decay_to_one); fi
    python3 "$bench" --csv arm2.csv --rows 6 --cols 5 --sigma 2 --iterations 1500 --repeats 1 \
      --normalize zscore --topology "$topo" "${d[@]}" --dump-train tr.csv \
      --dump-init "init-$topo-$dec.csv" --dump-order order.txt --dump-weights "final-$topo-$dec.csv" > out.json
    python3 - "$topo-$dec" >> expected.csv <<'PY'
import json, sys
r = json.load(open("out.json"))["runs"][0]; m = r["metrics_train"]
print(f"{sys.argv[1]},{r['quantization_error']!r},{r['topographic_error']!r},{m['te_4']!r},{m['te_8']!r},{m['msqe']!r}")
PY
  done
done
cp tr.csv order.txt init-*.csv final-*.csv expected.csv "$out/"
echo "fixtures written to $out"

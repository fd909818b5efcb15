#!/usr/bin/env bash
# The scaling measurements of docs/performance.md that need whole processes: the flagship's
# peak memory against its simulated duration, and the whole catalog's wall time against the
# cores it may use (taskset). The per-tick curves come from `somalab bench dep|physics`.
# Usage (from anywhere): scripts/scaling.sh [CORES...]   (default: 1 and every core)
# Needs GNU time (Debian: apt-get install time) and taskset (util-linux).
set -euo pipefail
cd "$(dirname "$0")/.."
for tool in /usr/bin/time taskset; do
  command -v "$tool" >/dev/null || { echo "scaling.sh: needs $tool" >&2; exit 1; }
done
cargo build --release -q -p somalab
bin=$PWD/target/release/somalab
out=$(mktemp -d)
trap 'rm -rf "$out"' EXIT

echo "dep-pendulum: peak resident memory against run.duration"
echo "| run.duration (s) | wall (s) | real-time factor | peak RSS (MB) |"
echo "| --- | --- | --- | --- |"
for d in 30 150 600 3600; do
  /usr/bin/time -f "%e %M" -o "$out/time" "$bin" run dep-pendulum --quiet \
    --set "run.duration=$d" --out "$out/run-$d" >/dev/null
  read -r wall kb <"$out/time"
  awk -v d="$d" -v w="$wall" -v kb="$kb" \
    'BEGIN { printf "| %d | %.1f | %.0f× | %.0f |\n", d, w, d / w, kb / 1024 }'
  rm -rf "$out/run-$d"
done

cores=("$@")
[ ${#cores[@]} -gt 0 ] || cores=(1 "$(nproc)")
echo
echo "the whole catalog ($("$bin" list | wc -l) scenarios, one process per scenario, as many at once as cores)"
echo "| cores | wall (s) |"
echo "| --- | --- |"
for n in "${cores[@]}"; do
  cpus=$(seq -s, 0 $((n - 1)))
  start=$(date +%s.%N)
  "$bin" list | awk '{print $1}' | taskset -c "$cpus" xargs -P "$n" -I{} \
    sh -c "'$bin' run {} --quiet --out '$out/cat-$n/{}' >/dev/null 2>&1 || echo 'failed: {}' >&2"
  end=$(date +%s.%N)
  awk -v n="$n" -v s="$start" -v e="$end" 'BEGIN { printf "| %d | %.0f |\n", n, e - s }'
  rm -rf "$out/cat-$n"
done

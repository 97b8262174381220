#!/usr/bin/env bash
# How long a replica on NATS takes to see a stalled nats-server: runs the
# partition test of tests/replicas.rs (a real nats-server stopped with
# SIGSTOP under eight queued writes) RUNS times and prints each run's time to
# the first 503 `storage_unavailable` and to the first read carrying
# X-Twinpath-Stale-Seconds, then their medians. Needs nats-server (see
# .ci/test); builds the test in release first.
#
#   scripts/partition_detection.sh [RUNS]      # default 9
set -euo pipefail
cd "$(dirname "$0")/.."
runs="${1:-9}"
bin=$(cargo test --release --test replicas --no-run --message-format=json 2>/dev/null \
  | grep -o '"executable":"[^"]*replicas-[^"]*"' | head -1 | cut -d'"' -f4)
refusals=() stale=()
for _ in $(seq "$runs"); do
  line=$("$bin" stalled --nocapture 2>&1 | grep 'partition seen')
  echo "$line"
  r=$(sed -E 's/.*first 503 after ([0-9]+) ms.*/\1/' <<<"$line")
  s=$(sed -E 's/.*first stale read after ([0-9]+) ms.*/\1/' <<<"$line")
  refusals+=("$r") stale+=("$s")
done
median() { printf '%s\n' "$@" | sort -n | awk '{a[NR]=$1} END {print (NR % 2) ? a[(NR+1)/2] : (a[NR/2] + a[NR/2+1]) / 2}'; }
echo "median of $runs runs: first 503 after $(median "${refusals[@]}") ms, first stale read after $(median "${stale[@]}") ms"

#!/usr/bin/env bash
# Dispatch benchmark: a master pushes trivial jobs through 1, 2 and 8 worker processes over
# loopback TCP and prints jobs per second and the latency the dispatch adds per job.
# Usage: scripts/bench-dispatch.sh [JOBS] [PREFETCH]   (defaults 100000 and 1)
set -euo pipefail
cd "$(dirname "$0")/.."
jobs=${1:-100000}
prefetch=${2:-1}
cargo build --release --locked -p quietwheel-master -p quietwheel-worker >&2
bin=target/release
for workers in 1 2 8; do
  port=$(python3 -c 'import socket; s=socket.socket(); s.bind(("127.0.0.1",0)); print(s.getsockname()[1])')
  pids=()
  for ((k = 0; k < workers; k++)); do
    RUST_LOG=warn "$bin/quietwheel-worker" --no-multicast --connect "tcp/127.0.0.1:$port" \
      --run bench --prefetch "$prefetch" --id "bench-w$k" &
    pids+=($!)
  done
  RUST_LOG=warn "$bin/quietwheel-master" bench-dispatch --no-multicast --listen "tcp/127.0.0.1:$port" \
    --workers "$workers" --jobs "$jobs" || status=$?
  kill "${pids[@]}" 2>/dev/null || true
  wait "${pids[@]}" 2>/dev/null || true
  if [ "${status:-0}" != 0 ]; then exit "$status"; fi
done

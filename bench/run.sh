#!/usr/bin/env bash
# Runs both benchmarks: builds graspfind_bench (Release) in build/bench, runs it on its synthetic
# frame (stages, Sobel and copy, scoring growth, peak memory), then python -m graspfind.bench
# on the rendered scenes with the same binary as its C++ reference. Figures go to stdout and, as
# JSON, to build/bench/cpp.json and build/bench/python.json.
#   bash bench/run.sh            # the full run (a few minutes: brute-force scoring up to 10^5)
#   bash bench/run.sh --quick    # a smoke run in seconds
# The Python side imports the installed graspfind_cpp: after changing the core, `pip install .`.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="$root/build/bench"
generator=()
if command -v ninja >/dev/null; then generator=(-G Ninja); fi
cmake -S "$root" -B "$build" "${generator[@]}" -DCMAKE_BUILD_TYPE=Release \
  -DGRASPFIND_BUILD_BENCHMARKS=ON -DGRASPFIND_BUILD_TESTS=OFF -DGRASPFIND_BUILD_CLI=OFF >/dev/null
cmake --build "$build" --target graspfind_bench >/dev/null
binary="$build/bench/graspfind_bench"

"$binary" "$@" --json "$build/cpp.json"
echo
PYTHONPATH="$root/python${PYTHONPATH:+:$PYTHONPATH}" \
  python -m graspfind.bench "$@" --bench-binary "$binary" --json "$build/python.json"

#!/usr/bin/env bash
# The studio against the command line: `kmg mesh` (mesh_seconds of --stats-json) against the studio's
# Run to convergence (the worker's time from Step 0 to the end, `--run --report`), alternately,
# N runs each, under Xvfb (software Vulkan) with fresh XDG directories.
#
#   cargo build --release -p kmg-cli -p kmg-app
#   tests/bench/studio_vs_cli.sh 7 hook
#   tests/bench/studio_vs_cli.sh 7 lshape 0.00625
set -euo pipefail
cd "$(dirname "$0")/../.."
n=$1
args=(--example "$2")
if [[ -n "${3:-}" ]]; then
    args+=(--h0 "$3")
fi
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
cli=()
studio=()
for _ in $(seq 1 "$n"); do
    target/release/kmg mesh "${args[@]}" -o "$tmp/m.msh" --stats-json "$tmp/s.json" >/dev/null
    cli+=("$(python3 -c "import json,sys; print(round(json.load(open(sys.argv[1]))['mesh_seconds'] * 1000, 1))" "$tmp/s.json")")
    run=$(mktemp -d -p "$tmp")
    data=$(mktemp -d -p "$tmp")
    chmod 700 "$run"
    out=$(XDG_RUNTIME_DIR=$run XDG_DATA_HOME=$data timeout 120 \
        xvfb-run -a -s "-screen 0 1600x1000x24" target/release/kmg-studio "${args[@]}" --run --report 2>&1)
    studio+=("$(grep -oE 'from Step 0 to the end [0-9.]+ ms' <<<"$out" | sed -E 's/.* ([0-9.]+) ms/\1/')")
done
median() { printf '%s\n' "$@" | sort -g | awk '{a[NR]=$1} END {print a[int((NR+1)/2)]}'; }
echo "kmg mesh (ms): ${cli[*]}; median $(median "${cli[@]}")"
echo "studio   (ms): ${studio[*]}; median $(median "${studio[@]}")"

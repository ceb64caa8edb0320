#!/usr/bin/env bash
# Best-of-ROUNDS points/s of two builds of the sweep kernel example, run alternately so
# that the host's noise falls on both alike (how the kernel variants in README.md were
# compared).
#
#   cargo build --release -p vbf-core --example sweep_kernel && cp target/release/examples/sweep_kernel /tmp/before
#   # ... change the kernel ...
#   cargo build --release -p vbf-core --example sweep_kernel
#   benches/alternate_kernel.sh 4 "after:" "before:" "after1:RAYON_NUM_THREADS=1 OUTPUTS=0" "before1:RAYON_NUM_THREADS=1 OUTPUTS=0"
#
# Each case is LABEL:ENV (environment assignments for the run); a label starting with
# "before" runs $BEFORE (default /tmp/before), any other target/release/examples/sweep_kernel.
# N (default 10000000) points, KIND (default grid: or points) as the example takes them.
set -euo pipefail
rounds=$1
shift
here=$(cd "$(dirname "$0")/.." && pwd)
declare -A best
for _ in $(seq "$rounds"); do
    for spec in "$@"; do
        label=${spec%%:*}
        envs=${spec#*:}
        bin=$here/target/release/examples/sweep_kernel
        [[ $label == before* ]] && bin=${BEFORE:-/tmp/before}
        # shellcheck disable=SC2086
        rate=$(env $envs "$bin" "${N:-10000000}" "${KIND:-grid}" | grep -o "[0-9.]*e[0-9]* points/s" | head -1 | cut -d' ' -f1)
        best[$label]=$(python3 -c "print(max(${best[$label]:-0}, $rate))")
    done
done
for spec in "$@"; do
    label=${spec%%:*}
    echo "$label ${best[$label]}"
done

#!/usr/bin/env bash
# Speed ratios of two builds of the DEM kernel in one run (docs/performance.md):
# dem_kernel_speed of a baseline build and of the current build, run alternately on the
# same saved discharge state (base first in even runs, new first in odd ones: the same
# binary against itself gave 0.95 at 1 thread with base always first; an even RUNS has each
# go first equally often, an odd one the base once more), on 1 and 2 threads; medians of
# RUNS runs each. The first one-thread run of a round follows the two-thread run of the same
# build (the last of the round before).
# The same binary against itself still scatters by 0.95-1.10 in medians of 10 on this
# 2-core machine: a ratio inside that is no change.
#
#   benchmarks/dem/speed_ratios.sh BASE_BIN NEW_BIN [RUNS=5] [STEPS=4000] [STATE=/tmp/dem_speed_state.bin] [GRAINS=3000]
#
# BASE_BIN: dem_kernel_speed built from the baseline's own sources, e.g.
#   git worktree add --detach /tmp/grandis-base main
#   g++ -std=c++20 -O3 -DNDEBUG -fopenmp -I/usr/include/eigen3 -I/tmp/grandis-base/include \
#       -I/tmp/grandis-base/examples /tmp/grandis-base/benchmarks/dem/kernel_speed.cpp -o /tmp/kernel_base
# NEW_BIN: build/release/bin/dem_kernel_speed. The state is prepared once, by BASE_BIN:
# a build reads the checkpoint formats of the builds before it (format 3 reads 2), not
# those after. Prints the load (uptime) before and after, each run's particle-steps/s,
# the final state hashes of both builds (equal: the same trajectory bit for bit), the
# bytes per grain (of the builds that print it), the medians and the ratios.
# WAIT=default|active|passive: OpenMP's wait policy for the runs. default (OMP_WAIT_POLICY
# unset, what `grandis dem` and `grandis study` get) spins a while in a barrier, then sleeps;
# passive sleeps at once (fair to other work on a shared machine, slow barriers).
set -euo pipefail
base=$1 new=$2 runs=${3:-5} steps=${4:-4000} state=${5:-/tmp/dem_speed_state.bin} grains=${6:-3000}
wait=${WAIT:-default}
case $wait in default | active | passive) ;; *) echo "speed_ratios.sh: WAIT=$wait is not one of default, active, passive" >&2; exit 2 ;; esac
if [[ ! -f $state ]]; then
    echo "speed_ratios.sh: preparing $state ($grains grains: pour, settle, 0.02 s of discharge; minutes at 3e4 grains)" >&2
    "$base" --prepare "$state" --grains "$grains" > /dev/null
fi
echo "load before: $(uptime)"
echo "OpenMP wait policy: $wait"
declare -A wall cpu m hash bytes
for ((k = 0; k < runs; ++k)); do
    for t in 1 2; do
        order="base new"; ((k % 2)) && order="new base" # alternate which goes first
        for which in $order; do
            bin=$base; [[ $which == new ]] && bin=$new
            if [[ $wait == default ]]; then
                line=$(env -u OMP_WAIT_POLICY "$bin" --state "$state" --steps "$steps" --threads "$t" --grains "$grains")
            else
                line=$(OMP_WAIT_POLICY=$wait "$bin" --state "$state" --steps "$steps" --threads "$t" --grains "$grains")
            fi
            w=$(sed -n 's/.*"particle_steps_per_second": \([0-9.e+]*\).*/\1/p' <<< "$line")
            c=$(sed -n 's/.*"particle_steps_per_cpu_second": \([0-9.e+]*\).*/\1/p' <<< "$line")
            wall[$which$t]="${wall[$which$t]:-} $w"
            cpu[$which$t]="${cpu[$which$t]:-} $c"
            hash[$which$t]=$(sed -n 's/.*"state_hash": "\([0-9a-f]*\)".*/\1/p' <<< "$line")
            bytes[$which]=$(sed -n 's/.*"bytes_per_grain": \([0-9.]*\).*/\1/p' <<< "$line")
            echo "run $k threads $t $which: $w particle-steps/s (wall), $c per CPU second"
        done
    done
done
echo "load after: $(uptime)"
# Equal hashes of the final state: the two builds follow the same trajectory bit for bit.
for t in 1 2; do
    same="trajectories differ"; [[ ${hash[base$t]} == "${hash[new$t]}" ]] && same="the same trajectory"
    echo "state hash, $t thread(s): base ${hash[base$t]}, new ${hash[new$t]} ($same)"
done
echo "bytes per grain: base ${bytes[base]:-n/a}, new ${bytes[new]:-n/a}"
median() { tr ' ' '\n' | grep -v '^$' | sort -g | awk '{a[NR]=$1} END {print (NR % 2) ? a[(NR+1)/2] : 0.5*(a[NR/2]+a[NR/2+1])}'; }
for key in base1 new1 base2 new2; do
    m[w$key]=$(echo "${wall[$key]}" | median)
    m[c$key]=$(echo "${cpu[$key]}" | median)
    echo "median $key: ${m[w$key]} particle-steps/s (wall), ${m[c$key]} per CPU second"
done
# 1 thread: per CPU second is the honest measure on a shared machine; 2 threads: only
# wall time means anything, and only on a quiet machine.
awk -v b1="${m[cbase1]}" -v n1="${m[cnew1]}" -v wb1="${m[wbase1]}" -v wn1="${m[wnew1]}" \
    -v b2="${m[wbase2]}" -v n2="${m[wnew2]}" 'BEGIN {
    printf "new/base, 1 thread, per CPU second: %.3f (wall: %.3f)\n", n1/b1, wn1/wb1
    printf "new/base, 2 threads, wall: %.3f\n", n2/b2
    printf "2 threads/1 thread, wall: base %.3f, new %.3f\n", b2/wb1, n2/wn1 }'

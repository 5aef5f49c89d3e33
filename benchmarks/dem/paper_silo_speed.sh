#!/usr/bin/env bash
# grandis against LIGGGHTS on the paper's silo (benchmarks/study/paper_silo.study: D_s = 30 d,
# D_o = 6 d, 3e4 grains, Y = 7e8 Pa, dt = 1.45e-6 s, P = 85 kPa), both from the study's own
# grains (docs/reports/dem_speed.md, "The paper's silo"):
# - grandis: dem_kernel_speed on a copy of the forced point's checkpoint (the running
#   discharge, all grains but a few hundred in the silo, without the energy tally, as the
#   study runs it), 1 and 2 threads alternately, RUNS pairs of STEPS steps;
# - LIGGGHTS 3.8: the deck of `grandis liggghts --from-settled` on the study's settled
#   column (settle 0.005 s, static 0.002 s, piston settling 0.01 s, discharge 0.005 s:
#   15172 steps of the dense column), serial and `mpirun -np 2`, LRUNS times each.
# Prints every run; particle-steps per second are grains x steps / wall time (LIGGGHTS: of
# each `run`, from its "Loop time" lines, less the piston's dummy atom). Needs the study's files,
# which are not committed (only points/ is): the settled column and a checkpoint of the
# forced point while it runs (a finished point's work/ folder is deleted). Start
#   grandis study --file benchmarks/study/paper_silo.study --out benchmarks/study/paper_silo \
#       --jobs 1 --threads 2 --checkpoint-wall 60
# and stop it (Ctrl-C or SIGTERM) once the forced point has written its first checkpoint,
# a minute or two into its discharge (the documented figures used one 0.03 s after the
# unplugging, 29721 grains; a later one has fewer grains and comparable rates). Nothing else
# on the machine meanwhile.
#
#   benchmarks/dem/paper_silo_speed.sh [BUILD=build/release] [RUNS=5] [STEPS=1000] [LRUNS=2]
set -euo pipefail
build=${1:-build/release} runs=${2:-5} steps=${3:-1000} lruns=${4:-2}
study=benchmarks/study/paper_silo
column=$study/columns/p30_s1/settled.bin point=$study/work/p30_Mp6.12466_s1/checkpoint.bin
[[ -f $column && -f $point ]] || { echo "paper_silo_speed.sh: needs $column and $point: start the paper silo's study and stop it once the forced point has checkpointed (this script's header says how)" >&2; exit 2; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
cp "$point" "$tmp/state.bin"
scene="--grains 30000 --Ds 0.03 --Y 7e8 --dt 1.45e-6 --Mp 6.124664576952577"
echo "load before: $(uptime)"
for ((k = 1; k <= runs; ++k)); do
    order="1 2"; ((k % 2)) || order="2 1"
    for t in $order; do
        echo "grandis pair $k, $t thread(s): $(env -u OMP_WAIT_POLICY "$build/bin/dem_kernel_speed" --state "$tmp/state.bin" $scene --pour \
            --steps "$steps" --threads "$t" --no-energy-balance)"
    done
done
"$build/bin/grandis" liggghts --from-settled "$column" $scene --Do 0.006 --rho 2500 --settle-time 0.005 --static-window 0.002 \
    --piston-settle-time 0.01 --t-max 0.005 --out "$tmp/deck" > /dev/null
for ((k = 1; k <= lruns; ++k)); do
    for np in 1 2; do
        rm -rf "$tmp/run" && cp -r "$tmp/deck" "$tmp/run"
        if ((np == 1)); then (cd "$tmp/run" && liggghts -in in.silo -log log.liggghts > stdout.txt 2>&1)
        else (cd "$tmp/run" && mpirun --allow-run-as-root --oversubscribe -np 2 liggghts -in in.silo -log log.liggghts > stdout.txt 2>&1); fi
        awk -v k="$k" -v np="$np" '/^Loop time of/ { t += $4; ps += $9 * ($12 - 1); printf "liggghts run %d, np %d, phase %d: %d steps, %s s, %.4g particle-steps/s\n", k, np, ++p, $9, $4, $9 * ($12 - 1) / $4 }
            END { printf "liggghts run %d, np %d, all phases: %.4g s, %.4g particle-steps/s\n", k, np, t, ps / t }' "$tmp/run/log.liggghts"
    done
done
echo "load after: $(uptime)"

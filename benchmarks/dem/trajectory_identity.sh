#!/bin/bash
# Whether two grandis binaries run the DEM to the same bits: 8 short scenes (free discharge
# at 1 and 2 threads with frames, a piston at 1 and 2 threads with checkpoints, a lattice
# fill with --limit-force and --no-energy-balance, re-insertion, two checkpoint + restart
# runs) and the LIGGGHTS deck of a scene, every output file compared by sha256sum; the JSON
# summaries without their speed and version fields (and the contact law, which must be
# hertz). A refactor of the kernel keeps a running study valid only if this passes against
# the binary the study runs.
#   bash benchmarks/dem/trajectory_identity.sh build/release/bin/grandis /path/to/old/grandis
# Exit 0 only when every file of every scene matches.
set -u
if [ $# -ne 2 ]; then echo "usage: $0 NEW_GRANDIS BASE_GRANDIS" >&2; exit 2; fi
NEW=$(realpath "$1")
BASE=$(realpath "$2")
W=${TMPDIR:-/tmp}/grandis-trajectory-identity
rm -rf "$W"; mkdir -p "$W"
S="--grains 700 --Ds 0.01 --Do 0.004 --progress-every 1000 --json"
fail=0
run() { # name, flags...
    local name=$1; shift
    for who in base new; do
        local bin=$BASE; [ $who = new ] && bin=$NEW
        local d="$W/$who/$name"; mkdir -p "$d"
        (cd "$d" && "$bin" dem $S --out "$d/out" "$@" > "$d/stdout.json" 2> "$d/stderr.txt"; echo $? > "$d/rc")
    done
}
restart() { # name, t1, t2, flags...: a run to t1 with checkpoints, then --restart to t2
    local name=$1 t1=$2 t2=$3; shift 3
    for who in base new; do
        local bin=$BASE; [ $who = new ] && bin=$NEW
        local d="$W/$who/$name"; mkdir -p "$d"
        (cd "$d" && "$bin" dem $S --out "$d/out" --t-max "$t1" --checkpoint-every 0.05 "$@" > "$d/first.json" 2> "$d/stderr1.txt"
         cp "$d/out/checkpoint.bin" "$d/first_checkpoint.bin"
         "$bin" dem $S --out "$d/out" --t-max "$t2" --checkpoint-every 0.05 --restart "$d/out/checkpoint.bin" "$@" > "$d/stdout.json" 2> "$d/stderr.txt"; echo $? > "$d/rc")
    done
}
run free1   --t-max 0.3 --threads 1 --vtk-every 0.05
run free2   --t-max 0.3 --threads 2 --vtk-every 0.05
run piston1 --t-max 0.25 --Mp 0.004 --threads 1
run piston2 --t-max 0.25 --Mp 0.004 --threads 2 --checkpoint-every 0.1
run lattice --t-max 0.2 --fill lattice --limit-force --no-energy-balance --threads 2 --seed 7
run reinsert --t-max 0.2 --reinsert --threads 1 --e 0.6 --mu 0.3
restart restart1 0.12 0.3 --threads 1
restart restart2p 0.15 0.3 --threads 2 --Mp 0.004
# The LIGGGHTS deck of a scene (the writer must not change for hertz).
for who in base new; do
    bin=$BASE; [ $who = new ] && bin=$NEW
    d="$W/$who/deck"; mkdir -p "$d"
    "$bin" liggghts --grains 700 --Ds 0.01 --Do 0.004 --Mp 0.004 --out "$d/out" 2> "$d/stderr.txt" | sed "s#$W/$who#RUN#g" > "$d/stdout.txt"; echo $? > "$d/rc"
done
# Compare: every file but the speed fields of the JSON (wall-clock dependent).
for who in base new; do
    (cd "$W/$who" && find . -type f ! -name '*.json' ! -name 'stderr*' | sort | xargs sha256sum > ../$who.sha
     for f in $(find . -name '*.json' | sort); do
         python3 -c "import json,sys; d=json.load(open(sys.argv[1])); [d.pop(k,None) for k in ('particle_steps_per_second','grandis_version')]; law=d.pop('contact_law','hertz'); d.pop('characteristic_velocity',None); assert law=='hertz', law; print(sys.argv[1], json.dumps(d, sort_keys=True))" "$f"
     done > ../$who.json.txt)
done
nfiles=$(wc -l < "$W/base.sha")
if diff "$W/base.sha" "$W/new.sha" > "$W/diff.txt" && diff "$W/base.json.txt" "$W/new.json.txt" >> "$W/diff.txt"; then
    echo "trajectory_identity.sh: all $nfiles files and $(wc -l < "$W/base.json.txt") JSON summaries identical (sha256sum)"
else
    echo "trajectory_identity.sh: MISMATCH"; cat "$W/diff.txt" | head -40; fail=1
fi
grep -L '^0$' $W/*/*/rc | sed 's/^/nonzero exit: /'
exit $fail

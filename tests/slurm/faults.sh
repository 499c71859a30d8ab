#!/usr/bin/env bash
# Faults under the scheduler, on a sweep made through a running test cluster
# (tests/slurm/start.sh): one step is cancelled (scancel) while it writes,
# another runs out of time, and make either stops (the default) or makes the
# rest (-k); a rerun then makes exactly what is missing.
#
#   bash tests/slurm/faults.sh [STATE]      # STATE defaults to target/slurm
#
# The sweep (written to STATE/faults/sweep.json): first two slow runs of about
# 3 × LIMIT each (their length from a short timed run here), SLOW_A (a kept trajectory and its vmax) and SLOW_B (piped into
# fluctuation), then six quick runs (18 files). LAUNCH is the Makefile's
# SRUN with `timeout --kill-after=2 LIMIT` inside the step (LIMIT 4 s): the
# time limit used is timeout's, enforced to the second, not srun's --time,
# which slurmctld acts on 0-30 s late (tests/slurm/README.md). A step is
# cancelled with `scancel JOB.STEP` (SIGKILL to its processes at once).
#
#   1. make -j2 (stop at the first error): SLOW_A cancelled, SLOW_B timed
#      out; make fails (2), waits for the running step, starts nothing new;
#      no quick file made, no final name of a failed target exists.
#   2. make -j2 -k (keep going): the same two faults; every quick file is
#      made, the failed targets and SLOW_A's vmax (its dependant) are not.
#   3. make -j2 without the limit: only the 3 missing files are made; the
#      18 made before are untouched (same mtimes); make -q finds nothing to do.
# Temporaries (.NAME.tmp-PID) that killed stages leave are counted and
# reported (`measured:`); a rerun must not trip over them.
set -euo pipefail

here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
. "$here/lib.sh"
repo=$(cd "$here/../.." && pwd)
state=$(realpath -m "${1:-$repo/target/slurm}")
cd "$repo"
limit=${FAULTS_LIMIT_S:-4}

join_cluster faults.sh "$state"
work=$state/faults
rm -rf "$work"
mkdir -p "$work"

make build -s >/dev/null
# The slow runs' length: about 3 × LIMIT of wall time on this machine as it
# is now (a timed short run of the same system; FAULTS_SLOW_T_US sets it).
if [[ -n ${FAULTS_SLOW_T_US:-} ]]; then
    slow_t=$FAULTS_SLOW_T_US
else
    t0=$EPOCHREALTIME
    target/release/chain-sim run preset:steel-n38-dw-5 --t-end-us 200000 --sample-every-us 1000 -q -o /dev/null
    t1=$EPOCHREALTIME
    slow_t=$(awk -v a="$t0" -v b="$t1" -v l="$limit" \
        'BEGIN { t = 200000 * 3 * l / (b - a); printf "%d", (int(t / 1000) + 1) * 1000 }')
    measured "slow runs: ${slow_t} µs of steel-n38-dw-5 (200000 µs took $(awk -v a="$t0" -v b="$t1" 'BEGIN { printf "%.2f", b - a }') s here: about $((3 * limit)) s each)"
fi

cat >"$work/sweep.json" <<JSON
{"about": "tests/slurm/faults.sh: two slow runs first, then quick ones",
 "groups": [
  {"presets": ["steel-n38-dw-5"], "overrides": {"t_end_us": $slow_t, "sample_every_us": 1000},
   "analyses": ["vmax"], "trajectory": "keep"},
  {"presets": ["steel-n38-dw-75"], "overrides": {"t_end_us": $slow_t, "sample_every_us": 1000},
   "analyses": ["fluctuation"]},
  {"presets": ["steel-n38-dw-19", "homogeneous-n38-pvc"],
   "overrides": {"t_end_us": [2000, 3000, 4000]}, "analyses": ["vmax", "energy"]}
 ]}
JSON
dir=$work/out
mk=(make -j"$cpus" SWEEP="$work/sweep.json" SWEEP_DIR="$dir")
"${mk[@]}" -s sweep-rules >/dev/null 2>&1
t=$(target/release/chain-sim plan "$work/sweep.json" --dir "$dir" --ns-per-grain-step 1 --json)
# the files of the sweep, in order, from the plan (no jq, no python needed)
mapfile -t all < <(grep -o '"path": "[^"]*"' <<<"$t" | cut -d'"' -f4)
slow_a_traj=${all[0]} slow_a_vmax=${all[1]} slow_b=${all[2]}
quick=("${all[@]:3}")
# 2 systems x 3 lengths, each a trajectory, vmax and energy
check "the sweep expands to 21 files (3 slow, 18 quick)" same "${#all[@]}:${#quick[@]}" 21:18

# Runs `make ARGS... sweep` inside salloc in the background, cancels the
# step making SLOW_A once it has written for a second, and waits.
# Sets rc (make's status) and log.
run_with_faults() {  # name make-args...
    local name=$1; shift
    log=$work/$name.log
    local launch="\$(SRUN) timeout --kill-after=2 $limit"
    salloc -Q -N1 -n"$cpus" -J "faults-$name" \
        "${mk[@]}" "$@" sweep LAUNCH="$launch" >"$log" 2>&1 &
    local pid=$! job= step= tmp=
    local step_name=${slow_a_traj##*/}
    for _ in $(seq 1 300); do
        job=$(squeue -h -n "faults-$name" -o %i | head -n1)
        [[ -n $job ]] && step=$(squeue -h -s -j "$job" -o '%i %j' | awk -v n="$step_name" '$2 == n { print $1 }')
        [[ -n $step ]] && break
        sleep 0.1
    done
    # Let it write (its temporary exists), then cancel it.
    for _ in $(seq 1 50); do
        tmp=$( { find "${slow_a_traj%/*}" -name ".$step_name.tmp-*" 2>/dev/null || true; } | head -n1)
        [[ -n $tmp ]] && break
        sleep 0.1
    done
    sleep 1
    cancelled_step=$step
    cancelled_tmp=$tmp
    [[ -n $step ]] && scancel "$step"
    wait "$pid" && rc=0 || rc=$?
}
exists() { [[ -e $1 ]]; }
absent() { [[ ! -e $1 ]]; }
count_present() { local n=0 f; for f in "$@"; do [[ -e $f ]] && n=$((n + 1)); done; echo "$n"; }
temporaries() { find "$dir" -name '.*.tmp-*' | wc -l; }

# ---- 1. stop at the first error (the default) --------------------------------
run_with_faults stop
check "(1) the step making SLOW_A was found and cancelled while writing ($cancelled_step, ${cancelled_tmp:+temporary seen})" \
    test -n "$cancelled_step" -a -n "$cancelled_tmp"
check "(1) make fails (status 2)" same "$rc" 2
check "(1) make reports the cancelled step (Error 137)" grep -q "${slow_a_traj##*/}\] Error 137" "$log"
check "(1) make reports the timed-out step (timeout's Error 124)" grep -q "${slow_b##*/}\] Error 124" "$log"
check "(1) make waited for the running step, then stopped" grep -q "Waiting for unfinished jobs" "$log"
check "(1) no failed target exists under its name" \
    same "$(count_present "$slow_a_traj" "$slow_a_vmax" "$slow_b")" 0
check "(1) nothing after the failure was started: no quick file" \
    same "$(count_present "${quick[@]}")" 0
measured "(1) temporaries left by the killed stages: $(temporaries) ($(find "$dir" -name '.*.tmp-*' -printf '%P ' ))"

# ---- 2. keep going (-k) ------------------------------------------------------
run_with_faults keep-going -k
check "(2) the step making SLOW_A was cancelled again ($cancelled_step)" test -n "$cancelled_step"
check "(2) make -k fails (status 2)" same "$rc" 2
check "(2) every quick file is made (18)" same "$(count_present "${quick[@]}")" 18
check "(2) the failed targets and SLOW_A's dependant are not" \
    same "$(count_present "$slow_a_traj" "$slow_a_vmax" "$slow_b")" 0
check "(2) make -k ends with the goal not remade because of errors" \
    grep -q "Target 'sweep' not remade because of errors" "$log"
check "(2) SLOW_A's vmax (its dependant) was never started" \
    bash -c '! grep -q "chain-analyze vmax $1" "$2"' _ "$slow_a_traj" "$log"
left=$(temporaries)
measured "(2) temporaries left by killed stages so far: $left"
stat -c '%n %Y.%y' "${quick[@]}" >"$work/quick.mtimes"

# ---- 3. rerun: only what is missing ------------------------------------------
t0=$EPOCHREALTIME
salloc -Q -N1 -n"$cpus" -J faults-rerun \
    "${mk[@]}" sweep LAUNCH='$(SRUN)' >"$work/rerun.log" 2>&1 && rc=0 || rc=$?
t1=$EPOCHREALTIME
check "(3) the rerun succeeds" same "$rc" 0
made=$(grep -c "$dir" "$dir/log/stages.txt" 2>/dev/null || echo 0)
check "(3) it made only the 3 missing files (stage log: $made lines over the three makes)" \
    same "$(tail -n 3 "$dir/log/stages.txt" | awk '{ print $2 }' | sort | tr '\n' ' ')" \
         "$(printf '%s\n' "$slow_a_traj" "$slow_a_vmax" "$slow_b" | sort | tr '\n' ' ')"
check "(3) the rerun ran exactly 3 stages" \
    same "$(grep -c '^+ .*srun' "$work/rerun.log")" 3
check "(3) the 18 files made before are untouched" \
    cmp -s "$work/quick.mtimes" <(stat -c '%n %Y.%y' "${quick[@]}")
check "(3) every file of the sweep exists" same "$(count_present "${all[@]}")" 21
check "(3) make -q finds nothing to do" "${mk[@]}" -q sweep
measured "(3) rerun of the 3 missing files: $(seconds "$t0" "$t1") s; temporaries still there: $(temporaries) (a rerun writes its own, under its own pid)"

summary faults

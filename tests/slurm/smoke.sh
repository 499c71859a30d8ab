#!/usr/bin/env bash
# Smoke test of a running test cluster (tests/slurm/start.sh) in the way the
# pipelines would use it: make -j inside an allocation, every stage a job
# step through a launcher variable. Also measures, with tests/slurm/probe.sh,
# what a stage and its launcher see when a step is cancelled or runs out of
# time (exit status of srun, signals and their order, time to clean up).
#
#   bash tests/slurm/smoke.sh [STATE]          # STATE defaults to target/slurm
#   SMOKE_PARTS='a b' bash tests/slurm/smoke.sh        # some parts only
#                                  # (default 'a b c'; (c) takes 60-95 s)
#
# Parts:
#   (a) tests/slurm/toy/Makefile with make -j through
#       LAUNCH='srun -N1 -n1 --exclusive ...': outputs equal a local run's,
#       one step per target, steps side by side up to the CPUs, a second make
#       runs nothing;
#   (b) scancel: of a step inside make -k (the target is deleted, the other
#       targets finish, a rerun makes only what is missing), and with probes:
#       scancel STEP, scancel --signal=TERM STEP, SIGINT (once, and with
#       --quit-on-interrupt) and SIGTERM sent to srun;
#   (c) time limit: srun --time=1 on a probe whose cleanup outlasts KillWait,
#       and on a make target beside it.
# Prints one `ok`/`not ok` line per check, the measurements as `measured:`
# lines, and ends with `smoke: N passed, N failed`; exits 1 if any failed.
# Work files go to STATE/smoke (kept for inspection; removed at the next run).
set -euo pipefail

here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
. "$here/lib.sh"
probe=$here/probe.sh
toy=$here/toy/Makefile
# Every stage through one launcher; the step is named after its target, so
# squeue -s shows which target each step makes (make expands $(@F) because
# a command-line variable is expanded recursively inside the recipe).
LAUNCH='srun -N1 -n1 --exclusive --quiet --job-name=$(@F)'

# Read a probe log: the time of the first line whose event is $2 (empty if
# none), and the list of signals it got, in order.
event_time() { awk -v e="$2" '{ t = $1; $1 = $2 = ""; sub(/^ +/, ""); if ($0 == e) { print t; exit } }' "$1"; }
signals_seen() { awk '$3 == "got" { printf "%s%s", sep, $4; sep = "," } END { if (!sep) printf "none"; print "" }' "$1"; }
# b - a in seconds, 3 decimals ("?" if either is missing).
dt() { if [[ -n ${1:-} && -n ${2:-} ]]; then awk -v a="$1" -v b="$2" 'BEGIN { printf "%.3f", b - a }'; else echo "?"; fi; }

# Wait (bounded) until a probe or stage has started, so a signal sent next
# finds it running.
wait_for_line() {  # file event timeout_s
    local end=$((SECONDS + $3))
    until [[ -e $1 ]] && grep -q " $2" "$1"; do
        (( SECONDS < end )) || return 1
        sleep 0.05
    done
}

# The step id (job.step) of this allocation's step named $1.
step_of() { squeue -h -s -j "$SLURM_JOB_ID" -o '%i %j' | awk -v n="$1" '$2 == n { print $1; exit }'; }

# One probe experiment inside the allocation:
#   experiment NAME RUN_S CLEANUP_S ACTION [srun options]
# starts the probe as a step, waits until it runs, does ACTION, and writes
# NAME.result: srun's status, seconds from ACTION to srun's exit, the
# signals the probe got, whether its cleanup finished.
experiment() {
    local name=$1 run_s=$2 cleanup_s=$3 action=$4; shift 4
    local log=$work/$name.log
    srun -N1 -n1 --exclusive --job-name="$name" "$@" "$probe" "$log" "$run_s" "$cleanup_s" \
        2>"$work/$name.srun.err" &
    local srun_pid=$!
    wait_for_line "$log" start 30 || { echo "$name: probe did not start" >&2; }
    sleep 0.5
    local step t_act rc t_end
    step=$(step_of "$name")
    t_act=$EPOCHREALTIME
    case $action in
        scancel)      scancel "$step" ;;
        scancel-term) scancel --signal=TERM "$step" ;;
        int)          kill -INT "$srun_pid" ;;
        term)         kill -TERM "$srun_pid" ;;
        none)         ;;
    esac
    wait "$srun_pid" && rc=0 || rc=$?
    t_end=$EPOCHREALTIME
    local done_=no
    grep -q ' cleanup-done$' "$log" && done_=yes
    printf 'rc=%s exit_after_s=%s signals=%s cleanup_done=%s step=%s srun_exit_at=%s\n' \
        "$rc" "$(dt "$t_act" "$t_end")" "$(signals_seen "$log")" "$done_" "$step" "$t_end" \
        >"$work/$name.result"
}

# ---------------------------------------------------------------- inside
# `smoke.sh --in-alloc PART WORK` runs PART inside the allocation that the
# outer run made with salloc.
if [[ ${1:-} == --in-alloc ]]; then
    part=$2 work=$3
    case $part in
    signals)
        # A scancel'd step; one sent SIGTERM by scancel; srun itself sent
        # SIGINT once (what a terminal's Ctrl-C gives every process of the
        # foreground group, make's srun children included), with and
        # without --quit-on-interrupt; srun sent SIGTERM (what make sends
        # its children when it is itself terminated).
        experiment b-scancel        60 2 scancel
        experiment b-scancel-term   60 2 scancel-term
        experiment b-srun-int        4 2 int
        experiment b-srun-int-quit  60 2 int --quit-on-interrupt
        experiment b-srun-term      60 2 term
        ;;
    timelimit)
        # Side by side (two CPUs): a probe step with a 1-minute limit whose
        # cleanup (20 s) outlasts KillWait, and make -k over two targets,
        # the second of which outlives the same limit.
        experiment c-timelimit 300 20 none --time=1 &
        make -k -s -f "$toy" -j1 PARTS=2 STAGE_S=1 SLOW=2 SLOW_S=300 OUT="$work/c" \
            LAUNCH="${LAUNCH/--exclusive/--exclusive --time=1}" >"$work/c.make.log" 2>&1 \
            && echo 0 >"$work/c.make.rc" || echo $? >"$work/c.make.rc"
        wait
        ;;
    esac
    exit 0
fi

# ---------------------------------------------------------------- outside
state=$(realpath -m "${1:-$here/../../target/slurm}")
join_cluster smoke.sh "$state"
work=$state/smoke
rm -rf "$work"
mkdir -p "$work"
killwait=$(scontrol show config | awk -F= '/^KillWait/ { gsub(/[^0-9]/, "", $2); print $2 }')

want() { [[ " ${SMOKE_PARTS:-a b c} " == *" $1 "* ]]; }
# A probe experiment's result line, and one field of it.
r() { cat "$work/$1.result" 2>/dev/null || echo "rc=? (no result)"; }
field() { r "$1" | tr ' ' '\n' | awk -F= -v k="$2" '$1 == k { print $2 }'; }
salloc_in() {  # part jobname ; runs `smoke.sh --in-alloc part` in a fresh allocation
    salloc -Q -N1 -n"$cpus" -J "$2" bash "${BASH_SOURCE[0]}" --in-alloc "$1" "$work"
}

echo "smoke: cluster at $state, $cpus CPUs, KillWait=${killwait}s"

# ---- (a) make -j, one step per target ---------------------------------------
if want a; then
parts=6 stage_s=2
make -s -f "$toy" -j"$parts" PARTS=$parts STAGE_S=$stage_s OUT="$work/a-local"
t0=$EPOCHREALTIME
salloc -Q -N1 -n"$cpus" -J smoke-a \
    make -s -f "$toy" -j"$parts" PARTS=$parts STAGE_S=$stage_s OUT="$work/a" LAUNCH="$LAUNCH" \
    >"$work/a.make.log" 2>&1 && a_rc=0 || a_rc=$?
t1=$EPOCHREALTIME
check "(a) make -j$parts through srun succeeds" same "$a_rc" 0
check "(a) sum.txt is right (91)" same "$(cat "$work/a/sum.txt" 2>/dev/null)" 91
check "(a) every output equals the local run's" \
    diff -r -x '*.meta' "$work/a-local" "$work/a"
check "(a) all stages ran in one allocation" \
    same "$(cut -d' ' -f1 "$work"/a/part-*.meta | sort -u | wc -l)" 1
check "(a) each target was its own step" \
    same "$(cut -d' ' -f2 "$work"/a/part-*.meta | sort -u | wc -l)" "$parts"
# Most stages running at any one time, from their start/end stamps.
overlap=$(sed 's/.*start=\([0-9.]*\) end=\([0-9.]*\)/\1 1\n\2 -1/' "$work"/a/part-*.meta | sort -n |
          awk '{ n += $2; if (n > m) m = n } END { print m }')
want_overlap=$(( cpus < parts ? cpus : parts ))
check "(a) $want_overlap steps ran side by side (measured $overlap), never more than the $cpus CPUs" same "$overlap" "$want_overlap"
check "(a) a second make has nothing to do" \
    make -q -f "$toy" PARTS=$parts STAGE_S=$stage_s OUT="$work/a" LAUNCH="$LAUNCH"
ideal=$(( (parts + cpus - 1) / cpus * stage_s ))
measured "(a) $parts stages of ${stage_s}s on $cpus CPUs: $(dt "$t0" "$t1") s wall with salloc (ideal ${ideal} s)"
fi

# ---- (b) scancel -------------------------------------------------------------
if want b; then
# make -k: part 2 sleeps 300 s and is cancelled once it runs.
salloc -Q -N1 -n"$cpus" -J smoke-b \
    make -k -s -f "$toy" -j"$cpus" PARTS=4 STAGE_S=1 SLOW=2 SLOW_S=300 OUT="$work/b" LAUNCH="$LAUNCH" \
    >"$work/b.make.log" 2>&1 &
make_pid=$!
step=
for _ in $(seq 1 300); do
    job=$(squeue -h -n smoke-b -o %i | head -n1)
    [[ -n $job ]] && step=$(squeue -h -s -j "$job" -o '%i %j' | awk '$2 == "part-2.txt" { print $1 }')
    [[ -n $step ]] && break
    sleep 0.1
done
sleep 1
t0=$EPOCHREALTIME
[[ -n $step ]] && scancel "$step"
wait "$make_pid" && b_rc=0 || b_rc=$?
t1=$EPOCHREALTIME
check "(b) the slow target's step was found running" test -n "$step"
check "(b) make -k fails (status 2) after the scancel" same "$b_rc" 2
b_err=$(grep -o 'part-2.txt\] Error [0-9]*' "$work/b.make.log" | grep -o '[0-9]*$' || true)
check "(b) make saw srun fail with 137 (SIGKILL) for part-2.txt (saw: ${b_err:-nothing})" same "$b_err" 137
check "(b) the cancelled target left no file, no temporary" \
    test ! -e "$work/b/part-2.txt" -a ! -e "$work/b/part-2.txt.tmp"
check "(b) the other targets finished" \
    test -s "$work/b/part-1.txt" -a -s "$work/b/part-3.txt" -a -s "$work/b/part-4.txt"
check "(b) the target that needs the cancelled one was not made" test ! -e "$work/b/sum.txt"
measured "(b) scancel to make -k exit (parts 3, 4 of 1 s each may still be running): $(dt "$t0" "$t1") s"
before=$(stat -c %Y.%N "$work"/b/part-{1,3,4}.txt | md5sum)
salloc -Q -N1 -n"$cpus" -J smoke-b2 \
    make -s -f "$toy" -j"$cpus" PARTS=4 STAGE_S=1 OUT="$work/b" LAUNCH="$LAUNCH" >>"$work/b.make.log" 2>&1 \
    && b2_rc=0 || b2_rc=$?
check "(b) a rerun completes" same "$b2_rc" 0
check "(b) the rerun made the missing ones (sum 30)" same "$(cat "$work/b/sum.txt" 2>/dev/null)" 30
check "(b) the rerun left the finished targets alone" \
    same "$(stat -c %Y.%N "$work"/b/part-{1,3,4}.txt | md5sum)" "$before"

# Probes: what the step's processes and srun see.
salloc_in signals smoke-signals >"$work/signals.log" 2>&1 || true
for e in b-scancel b-scancel-term b-srun-int b-srun-int-quit b-srun-term; do
    measured "($e) $(r "$e")"
done
check "(b) scancel STEP: SIGKILL at once, no signal to trap, srun exits 137" \
    same "$(field b-scancel rc) $(field b-scancel signals)" "137 none"
check "(b) scancel --signal=TERM STEP: the stage gets SIGTERM, cleans up, srun exits 143" \
    same "$(field b-scancel-term rc) $(field b-scancel-term signals) $(field b-scancel-term cleanup_done)" "143 TERM yes"
check "(b) one SIGINT to srun does not stop the step (it runs to its end, srun exits 0)" \
    same "$(field b-srun-int rc) $(field b-srun-int signals)" "0 none"
check "(b) srun --quit-on-interrupt: one SIGINT kills the step (137), no time to clean up" \
    same "$(field b-srun-int-quit rc) $(field b-srun-int-quit cleanup_done)" "137 no"
check "(b) SIGTERM to srun: the step is killed (137), the stage gets no SIGTERM" \
    same "$(field b-srun-term rc) $(field b-srun-term signals)" "137 none"
fi

# ---- (c) time limit ----------------------------------------------------------
if want c; then
    salloc_in timelimit smoke-timelimit >"$work/timelimit.log" 2>&1 || true
    log=$work/c-timelimit.log
    t_start=$(awk '$3 == "start" { print $1; exit }' "$log")
    t_term=$(event_time "$log" "got TERM")
    t_cont=$(event_time "$log" "got CONT")
    # srun returns once the killed step is gone: its exit time marks the
    # SIGKILL (the probe's last tick is up to 0.5 s before it).
    t_kill=$(field c-timelimit srun_exit_at)
    measured "(c-timelimit) $(r c-timelimit)"
    measured "(c) limit 60 s: SIGCONT, SIGTERM $(dt "$t_start" "$t_term") s after the step started," \
             "i.e. $(awk -v s="$(dt "$t_start" "$t_term")" 'BEGIN { printf "%.1f", s - 60 }') s late" \
             "(CONT to TERM $(dt "$t_cont" "$t_term") s); srun exited $(dt "$t_term" "$t_kill") s" \
             "after SIGTERM (KillWait ${killwait} s)"
    check "(c) the step was signalled after its limit, not before" \
        awk -v s="$(dt "$t_start" "${t_term:-0}")" 'BEGIN { exit !(s >= 59.5) }'
    check "(c) SIGCONT then SIGTERM, then killed (cleanup of 20 s cut short), srun exits 137" \
        same "$(field c-timelimit signals) $(field c-timelimit cleanup_done) $(field c-timelimit rc)" "CONT,TERM no 137"
    check "(c) killed KillWait after SIGTERM (±1 s)" \
        awk -v k="$killwait" -v s="$(dt "$t_term" "$t_kill")" 'BEGIN { exit !(s > k - 1 && s < k + 1) }'
    c_err=$(grep -o 'part-2.txt\] Error [0-9]*' "$work/c.make.log" | grep -o '[0-9]*$' || true)
    check "(c) make -k fails (2); srun exits 143 for the timed-out target (saw: ${c_err:-nothing})" \
        same "$(cat "$work/c.make.rc" 2>/dev/null) $c_err" "2 143"
    check "(c) the timed-out target left no file; the other one is there" \
        test ! -e "$work/c/part-2.txt" -a ! -e "$work/c/part-2.txt.tmp" -a -s "$work/c/part-1.txt"
fi

summary smoke

#!/usr/bin/env bash
# `make all QUICK=1` through a running test cluster (tests/slurm/start.sh),
# every stage a Slurm step of one allocation, compared number for number with
# a local QUICK build.
#
#   bash tests/slurm/pipeline.sh [STATE [LOCAL]]
#
# STATE: the cluster's state folder (default target/slurm); the Slurm build
# goes to STATE/out-quick, a record per step to STATE/steps/. LOCAL: the
# local QUICK build to compare with (default out-quick, as CI makes it just
# before); when it is not complete (`make -q QUICK=1 LOCAL/report/index.html`), the local
# build is made first into STATE/out-quick-local, and timed.
#
# Checks: make succeeds inside `salloc`; every stage (a line of the
# build's log/stages.txt) ran as its own step of that one allocation
# (tests/slurm/record.sh at the end of LAUNCH); the files under the two
# folders agree exactly (tests/regress/compare.py --rel-tol 0 --all-files);
# a second make has nothing to do; no temporary is left. Then a second
# Slurm build (STATE/out-quick-int) is interrupted as Ctrl-C would (SIGINT
# to make's process group) after 30 stages, and the same make again must
# complete it without remaking what was made, equal to the local build.
# Prints `ok`/`not
# ok` lines, `measured:` lines (local and Slurm wall times), and exits 1 if
# a check failed. Needs the Python of tests/python/run.sh (PYTHON, default
# target/venv-py/bin/python) for compare.py, and the binaries built.
set -euo pipefail

here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
. "$here/lib.sh"
repo=$(cd "$here/../.." && pwd)
state=$(realpath -m "${1:-$repo/target/slurm}")
cd "$repo"
local_out=${2:-out-quick}
python=${PYTHON:-$repo/target/venv-py/bin/python}

join_cluster pipeline.sh "$state"
[[ -x $python ]] || { echo "pipeline.sh: no $python (tests/python/run.sh makes it; or set PYTHON)" >&2; exit 1; }

make build -s >/dev/null

# (the page itself: `report` is a phony target, which make -q never finds made)
if make -q QUICK=1 FOUT="$local_out" "$local_out/report/index.html" 2>/dev/null; then
    echo "pipeline: comparing with the local build in $local_out"
else
    local_out=$state/out-quick-local
    rm -rf "$local_out"
    t0=$EPOCHREALTIME
    make -s -j"$cpus" all QUICK=1 FOUT="$local_out" >"$state/pipeline-local.log" 2>&1
    t1=$EPOCHREALTIME
    measured "local make -j$cpus all QUICK=1: $(seconds "$t0" "$t1") s wall"
fi

out=$state/out-quick
steps=$state/steps
rm -rf "$out" "$steps"
mkdir -p "$steps"
# The recommended launcher (the Makefile's SRUN), and a record of each step.
launch="\$(SRUN) $here/record.sh $steps"
t0=$EPOCHREALTIME
salloc -Q -N1 -n"$cpus" -J pipeline-quick \
    make -j"$cpus" all QUICK=1 FOUT="$out" LAUNCH="$launch" >"$state/pipeline-slurm.log" 2>&1 \
    && rc=0 || rc=$?
t1=$EPOCHREALTIME
slurm_s=$(seconds "$t0" "$t1")
measured "salloc -N1 -n$cpus make -j$cpus all QUICK=1 LAUNCH='\$(SRUN)': $slurm_s s wall"

check "make all QUICK=1 inside salloc succeeds (log: $state/pipeline-slurm.log)" same "$rc" 0
# salloc loses a signal death (tests/slurm/README.md): make -q says for sure.
check "a second make has nothing to do" make -q QUICK=1 FOUT="$out" "$out/report/index.html"
stages=$(wc -l 2>/dev/null <"$out/log/stages.txt" || echo 0)
records=$(find "$steps" -type f | wc -l)
check "every stage ran through the launcher ($records records, $stages stages)" \
    same "$records" "$stages"
jobs=$(cut -d' ' -f1 "$steps"/* 2>/dev/null | sort -u)
check "all stages ran in one allocation (job $jobs)" \
    same "$(wc -w <<<"$jobs")" 1
check "each stage was its own job step" \
    same "$(cut -d' ' -f2 "$steps"/* | grep -cv '^-$')" "$stages"
check "each step id is distinct" \
    same "$(cut -d' ' -f2 "$steps"/* | sort -u | wc -l)" "$stages"
pipes=$(grep -l 'through-file.sh' "$steps"/* | wc -l)
check "the N sweeps ran whole (the run and its analysis) inside their step (through-file.sh: $pipes steps)" test "$pipes" -gt 0
check "no temporary is left (.NAME.tmp-PID)" \
    same "$(find "$out" -name '.*.tmp-*' | wc -l)" 0
"$python" tests/regress/compare.py "$local_out" "$out" --rel-tol 0 --all-files \
    >"$state/pipeline-compare.txt" 2>&1 && cmp_rc=0 || cmp_rc=$?
check "every file and number equals the local build's ($(tail -n1 "$state/pipeline-compare.txt"))" \
    same "$cmp_rc" 0
measured "stages: $stages in $slurm_s s on $cpus CPUs; sum of the stages' own times $(awk '{ s += $1 } END { printf "%.1f", s }' "$out/log/stages.txt") s"

# ---- an interrupted cluster run resumes as a local one ------------------------
# Ctrl-C in a terminal sends SIGINT to make's process group (salloc gives it
# the terminal; srun with --quit-on-interrupt forwards it to the step):
# emulated by signalling that group once part of the build is made.
int=$state/out-quick-int
rm -rf "$int" "$steps-int"
mkdir -p "$steps-int"
salloc -Q -N1 -n"$cpus" -J pipeline-int \
    make -j"$cpus" all QUICK=1 FOUT="$int" LAUNCH="\$(SRUN) $here/record.sh $steps-int" \
    >"$state/pipeline-int.log" 2>&1 &
salloc_pid=$!
make_pid= group=
for _ in $(seq 1 600); do
    # (ps fails while salloc has no child yet)
    [[ -z $make_pid ]] && make_pid=$( { ps -o pid=,comm= --ppid "$salloc_pid" 2>/dev/null || true; } |
                                      awk '$2 == "make" { print $1; exit }')
    (( $(wc -l 2>/dev/null <"$int/log/stages.txt" || echo 0) >= 30 )) && break
    sleep 0.05
done
[[ -n $make_pid ]] && group=$(ps -o pgid= -p "$make_pid" | tr -d ' ')
if [[ -n $group && $group != "$(ps -o pgid= -p $$ | tr -d ' ')" ]]; then
    kill -INT -- "-$group"
fi
wait "$salloc_pid" || true
done_before=$(wc -l 2>/dev/null <"$int/log/stages.txt" || echo 0)
check "the interrupt found make's own process group ($group) while it ran ($done_before stages done)" \
    test -n "$group" -a "$done_before" -lt "$stages"
check "make stopped on the interrupt (Interrupt in its log)" grep -q "Interrupt" "$state/pipeline-int.log"
check "the interrupted build is not complete (make -q)" \
    bash -c '! make -q QUICK=1 FOUT="$1" "$1/report/index.html"' _ "$int"
find "$int" -name '*.parquet' -o -name '*.json' | sort | xargs stat -c '%n %Y.%y' >"$state/pipeline-int.mtimes"
measured "interrupted after $done_before of $stages stages; temporaries left: $(find "$int" -name '.*.tmp-*' | wc -l)"
salloc -Q -N1 -n"$cpus" -J pipeline-resume \
    make -j"$cpus" all QUICK=1 FOUT="$int" LAUNCH='$(SRUN)' >"$state/pipeline-resume.log" 2>&1 \
    && rc=0 || rc=$?
check "rerunning the same make completes it" same "$rc" 0
check "the files made before the interrupt were not made again" \
    cmp -s "$state/pipeline-int.mtimes" <(cut -d' ' -f1 "$state/pipeline-int.mtimes" | xargs stat -c '%n %Y.%y')
# Every stage logged at least once, or made whole by the interrupted build
# without its log line (the interrupt came after the stage renamed its
# target into place and before it logged its time; the rerun rightly does
# not make it again); twice only for a target make deleted on the interrupt
# after its stage had logged (it was still in its recipe).
whole_build=$(awk '{ print $2 }' "$out/log/stages.txt" | sed "s|^$out/|$int/|" | sort -u)
covered=$( { awk '{ print $2 }' "$int/log/stages.txt"; cut -d' ' -f1 "$state/pipeline-int.mtimes"; } |
           sort -u | comm -12 - <(cat <<<"$whole_build") | wc -l)
unlogged=$(comm -23 <(cut -d' ' -f1 "$state/pipeline-int.mtimes" | sort -u) \
                    <(awk '{ print $2 }' "$int/log/stages.txt" | sort -u) | comm -12 - <(cat <<<"$whole_build") | wc -l)
check "the stages before and after the interrupt add up to the whole build ($unlogged made whole but not logged)" \
    same "$covered" "$stages"
deleted=$(grep -c "Deleting file" "$state/pipeline-int.log" || true)
check "only a target deleted on the interrupt was made twice ($deleted deleted)" \
    test "$(awk '{ print $2 }' "$int/log/stages.txt" | sort | uniq -d | wc -l)" -le "$deleted"
"$python" tests/regress/compare.py "$local_out" "$int" --rel-tol 0 --all-files \
    >"$state/pipeline-int-compare.txt" 2>&1 && cmp_rc=0 || cmp_rc=$?
check "the resumed build equals the local one ($(tail -n1 "$state/pipeline-int-compare.txt"))" \
    same "$cmp_rc" 0

summary pipeline

# The chain toolkit. `make help` lists the targets.
#
#   make all          the main job: every figure of the paper and the report page
#                     (out/report/index.html); QUICK=1: short runs, small sweeps (out-quick/)
#   make fig1 ... fig13, make report   one figure, or the page
#   make trajectory   one paper preset (N = 38 steel, rubber walls) to Parquet
#   make install      the four tools into $(PREFIX)/bin (PREFIX=~/.local by default)
#   make python       the Python package chain_toolkit into the venv $(VENV) (target/venv-py)
#   make examples     every command of docs/examples/README.md (tapered, dimer, disordered, thermal, continued, interface)
#   make test         every test (what CI runs, through .ci/run)
#   make bench        ns per grain-step against a C velocity-Verlet yardstick

CARGO ?= cargo
BIN   := target/release
OUT   := out

# Recipes are bash with pipefail: a failing stage of a pipeline stops the
# target with that stage's error; a target whose recipe fails is deleted.
SHELL := bash
.SHELLFLAGS := -eu -o pipefail -c
.DELETE_ON_ERROR:
# Keep every file a pattern rule made (trajectories, tables): they are results.
.SECONDARY:

# The launcher: every stage command (a simulation, an analysis, a fit, a
# figure, the page; a run and its analysis through pipelines/lib/through-file.sh) runs
# as `$(LAUNCH) COMMAND`. Empty: here, as a plain process. On a cluster, set
# it to an srun line inside an allocation, and every stage is one job step
# (docs/cluster.md):
#   salloc -N 4 make -j 128 all LAUNCH='$(SRUN)'
#   salloc -N 4 make -j 128 all LAUNCH='srun -N1 -n1 --exclusive'
# SRUN is the recommended line (tests/slurm/README.md): one task on one CPU
# of the allocation, only its own CPUs, quiet while it waits for a free CPU,
# killed by one Ctrl-C (as a local stage), named after its target in
# `squeue -s`; SRUN_FLAGS adds to it (--mem-per-cpu=, --time=, ...).
LAUNCH ?=
SRUN_FLAGS ?=
SRUN = srun -N1 -n1 --exclusive --quiet --quit-on-interrupt --job-name=$(@F) $(SRUN_FLAGS)

.PHONY: help build install python examples test fuzz bench bench-sim bench-analyze bench-fit trajectory clean sweep plan sweep-rules
.DEFAULT_GOAL := help

help:
	@echo "make all          every figure (out/figN/) and the report page out/report/index.html; prints a timing table"
	@echo "make fig1 ... fig13   one figure and exactly what it needs; make report: the page"
	@echo "make all QUICK=1  the same with short runs and small sweeps, in out-quick/ (what CI runs; exact kernel)"
	@echo "make all KERNEL=exact  every run on the bit-reproducible kernel (KERNEL=avx2, avx512, portable: that kernel; default fastest)"
	@echo "make all THREADS=T  T kernel threads per run (default: CPUs / -j; 0: every CPU)"
	@echo "make all KEEP_ENSEMBLES=1  write the N = 38 ensembles to out/ensembles/ and keep them (default: none written, their analyses run in chain-sim's process)"
	@echo "make all FOUT=DIR the figures' files in DIR instead of out/ (out-quick/ with QUICK=1)"
	@echo "make all LAUNCH='\$$(SRUN)'  inside salloc/sbatch: every stage one Slurm step (SRUN_FLAGS='--mem-per-cpu=2G ...')"
	@echo "make sweep SWEEP=pipelines/sweeps/NAME.json   every run and analysis of a sweep -> $(OUT)/sweeps/NAME/ (LAUNCH as above)"
	@echo "make plan SWEEP=pipelines/sweeps/NAME.json    what a sweep costs: steps, core-hours, disk, steps submitted"
	@echo "  MAX_STEP_HOURS=24 (both): ensembles longer than a step may run are split into shards of members"
	@echo "make trajectory   simulate preset steel-n38-dw-19 (N=38 steel, rubber walls, 1 s) to $(OUT)/trajectories/"
	@echo "make traj-NAME    simulate any preset (see: $(BIN)/chain-sim presets)"
	@echo "make ens-NAME     an ensemble of any preset, MEMBERS (32) realisations in one run, to $(OUT)/ensembles/kK/"
	@echo "make install      the four tools into PREFIX/bin (PREFIX=~/.local; put PREFIX/bin on PATH)"
	@echo "make python       the Python package chain_toolkit (python/) built and installed into VENV (target/venv-py)"
	@echo "make examples     run every command of docs/examples/README.md (short runs, out/examples/)"
	@echo "make test         run every test (release build)"
	@echo "make fuzz         every input surface fuzzed, FUZZ_CASES (10000) cases each from FUZZ_SEED (fixed; FUZZ_SEED=random explores)"
	@echo "make bench        chain-sim against bench/baseline.c, chain-analyze on 10^8 rows, chain-fit erfc against scipy (bench-sim, bench-analyze, bench-fit)"
	@echo "make clean        remove $(OUT)/ and out-quick/ (not target/)"


# Every binary is built by the same single cargo invocation with one feature
# set, so every dependency compiles once (four `cargo build -p` runs
# resolved features four ways and compiled parquet four times). Each binary
# is out of date only when the sources of its own crates change, so editing
# chain-report reruns only the figures, not the analyses; the first stale
# binary's recipe builds them all, the others then find cargo with nothing
# to do.
TOOLS    := chain-sim chain-analyze chain-fit chain-report
BINARIES := $(TOOLS:%=$(BIN)/%)
crate-sources = $(shell find $(1:%=crates/%) -name '*.rs' -o -name Cargo.toml -o -name '*.ttf') \
                Cargo.toml Cargo.lock
LIB_CRATES := chain-physics chain-io

build: $(BINARIES)

# The four tools onto PATH: copied (not linked) into $(PREFIX)/bin, made
# first if stale. PREFIX reaches the recipe only through the environment
# (INSTALL_PREFIX), never pasted into shell text, so no character in it is
# run; one holding a newline is refused.
PREFIX ?= $(HOME)/.local
install: export INSTALL_PREFIX := $(PREFIX)
install: $(BINARIES)
	@[[ -n "$$INSTALL_PREFIX" && "$$INSTALL_PREFIX" != *$$'\n'* ]] || { echo "make install: PREFIX must be a path without newlines" >&2; exit 2; }
	@mkdir -p -- "$$INSTALL_PREFIX/bin"
	@for t in $(TOOLS); do install -m 0755 -- "$(BIN)/$$t" "$$INSTALL_PREFIX/bin/$$t"; done
	@printf 'installed %s into %s/bin\n' "$(TOOLS)" "$$INSTALL_PREFIX"
	@case ":$$PATH:" in *":$$INSTALL_PREFIX/bin:"*) ;; *) printf 'add it to PATH: export PATH="%s/bin:$$PATH"\n' "$$INSTALL_PREFIX";; esac

$(BIN)/chain-sim: $(call crate-sources,chain-sim $(LIB_CRATES)) data/materials.csv
$(BIN)/chain-analyze: $(call crate-sources,chain-analyze $(LIB_CRATES))
$(BIN)/chain-fit: $(call crate-sources,chain-fit $(LIB_CRATES))
$(BIN)/chain-report: $(call crate-sources,chain-report chain-fit $(LIB_CRATES))
$(BINARIES):
	$(CARGO) build --release --bins
	@touch $@

# The Python package chain_toolkit (python/: PyO3, abi3, built by maturin)
# installed into the virtual environment VENV, created when missing. The
# extension builds into target/ with the repository's release profile; it
# shares no artifacts with `make build` (its dependencies' features differ,
# arrow's `ffi` among them), so a cold build compiles arrow, parquet and
# the workspace crates again (7 min on 2 cores). `pip install ./python`
# builds the same package into any environment.
VENV ?= target/venv-py
python:
	@[ -x $(VENV)/bin/python ] || python3 -m venv $(VENV)
	@$(VENV)/bin/python -c 'import maturin' 2>/dev/null || $(VENV)/bin/pip install --quiet 'maturin>=1.7,<2'
	@rm -rf target/python-wheel
	CARGO_TARGET_DIR=$(CURDIR)/target $(VENV)/bin/maturin build --release --quiet \
	    -m python/Cargo.toml -i $(VENV)/bin/python -o target/python-wheel
	@$(VENV)/bin/pip install --quiet --no-deps --force-reinstall target/python-wheel/chain_toolkit-*.whl
	@$(VENV)/bin/pip install --quiet target/python-wheel/chain_toolkit-*.whl
	@echo "python: chain_toolkit installed in $(VENV); try:"
	@echo "  $(VENV)/bin/python -c 'import chain_toolkit as ct; df, rec = ct.run(\"preset:steel-n38-dw-19\", t_end_us=2000); print(df.shape, rec.dt_us)'"

# The worked examples as docs/examples/README.md writes them, and what
# they claim (tests/examples/run.sh; pyarrow from $(VENV), as CI makes it).
examples: $(BINARIES)
	PYTHON=$(VENV)/bin/python bash tests/examples/run.sh

trajectory: $(OUT)/trajectories/steel-n38-dw-19.parquet
	@echo "trajectory: $<  (inspect: $(BIN)/chain-sim check preset:steel-n38-dw-19)"

traj-%: $(OUT)/trajectories/%.parquet
	@echo "trajectory: $<"

# chain-sim writes to a temporary name and renames, so an interrupted run
# leaves nothing that Make would take for finished; with CHECKPOINT=5m (or a
# number of samples) a long run keeps a checkpoint and the next make resumes
# it (pipelines/lib/resumable.sh) instead of starting again.
CHECKPOINT ?=
export CHECKPOINT
$(OUT)/trajectories/%.parquet: $(BIN)/chain-sim
	@mkdir -p $(@D)
	$(T0) $(LAUNCH) pipelines/lib/resumable.sh $@ $(BIN)/chain-sim run preset:$* $(KERNEL_FLAG) -o $@ $(T1)

# The same profile and features as `build`, so the tests reuse its
# artifacts. (polars is not among them: its build costs more than all the
# rest; the Python consumer test reads our files with polars from PyPI, and
# `make bench-analyze` builds the Rust polars comparison.)
test:
	$(CARGO) test --workspace --release

# Every input surface fuzzed (tests named fuzz_*, each through
# chain_testkit::fuzz): FUZZ_CASES cases per surface, each with a deadline.
# The cases come from a fixed seed, so CI runs exactly the cases a change was
# checked with (a random seed once failed a landing on a case no one had
# seen); FUZZ_SEED=random explores new cases, FUZZ_SEED=N others.
FUZZ_CASES ?= 10000
FUZZ_SEED ?= 20261216
fuzz:
	$(if $(filter random,$(FUZZ_SEED)),,PROPTEST_RNG_SEED=$(FUZZ_SEED)) CHAIN_FUZZ_CASES=$(FUZZ_CASES) $(CARGO) test --workspace --release -- fuzz_

# The simulator against the C yardstick, then the analyses' single-pass
# throughput (arrow readers and polars lazy) on a 10^8-row trajectory.
bench: bench-sim bench-analyze bench-fit

bench-sim:
	bash bench/run.sh

bench-analyze:
	CHAIN_ANALYZE_BENCH_ROWS=$${CHAIN_ANALYZE_BENCH_ROWS:-1e8} $(CARGO) bench -p chain-analyze --features polars

# chain-fit erfc against scipy's curve_fit on the same 2·10^4 and 10^5
# points, interleaved, the ratio of the medians (bench/fit_scipy.py).
bench-fit:
	bash bench/fit-scipy.sh

clean:
	rm -rf $(OUT) out-quick

# chain-sim's flag for KERNEL (pipelines/figures.mk sets KERNEL): none for
# fastest (its default), --exact, or --kernel NAME.
KERNEL_FLAG = $(if $(filter exact,$(KERNEL)),--exact,$(if $(filter-out fastest,$(KERNEL)),--kernel $(KERNEL)))

include pipelines/figures.mk
include pipelines/lib/sweep.mk

# Ensembles of any preset: `make ens-PRESET [MEMBERS=32]` runs K = MEMBERS
# realisations in one process (member 0 the preset itself, the others
# perturbed; see docs/data-contract.md) into $(OUT)/ensembles/kK/PRESET.parquet
# (the folder names K, so another K is another file). CHECKPOINT applies.
MEMBERS ?= 32
ens-%: $(OUT)/ensembles/k$(MEMBERS)/%.parquet
	@echo "ensemble of $(MEMBERS): $<"
$(OUT)/ensembles/k$(MEMBERS)/%.parquet: $(BIN)/chain-sim
	@mkdir -p $(@D)
	$(T0) $(LAUNCH) pipelines/lib/resumable.sh $@ $(BIN)/chain-sim run preset:$* --members $(MEMBERS) $(KERNEL_FLAG) -o $@ $(T1)

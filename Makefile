# The chain toolkit. `make help` lists the targets.
#
#   make all          the main job: every figure of the paper and the report page
#                     (out/report/index.html); QUICK=1: short runs, small sweeps (out-quick/)
#   make fig1 ... fig10, make report   one figure, or the page
#   make trajectory   the main job for now: simulate a paper preset to Parquet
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

# Rebuild the binaries only when a source, the materials or a preset changes.
SIM_SOURCES := $(shell find crates/chain-sim crates/chain-io -name '*.rs' -o -name Cargo.toml) \
               Cargo.toml data/materials.csv $(wildcard pipelines/presets/*.json)
IO_SOURCES  := $(shell find crates/chain-io -name '*.rs' -o -name Cargo.toml) Cargo.toml
crate-sources = $(shell find crates/$(1) -name '*.rs' -o -name '*.ttf' -o -name Cargo.toml) $(IO_SOURCES)

.PHONY: help build test bench bench-sim bench-analyze trajectory clean
.DEFAULT_GOAL := help

help:
	@echo "make all          every figure (out/figN/) and the report page out/report/index.html; prints a timing table"
	@echo "make fig1 ... fig10   one figure and exactly what it needs; make report: the page"
	@echo "make all QUICK=1  the same with short runs and small sweeps, in out-quick/ (what CI runs)"
	@echo "make trajectory   simulate preset steel-n38-dw-19 (N=38 steel, rubber walls, 1 s) to $(OUT)/trajectories/"
	@echo "make traj-NAME    simulate any preset (see: $(BIN)/chain-sim presets)"
	@echo "make test         run every test (release build)"
	@echo "make bench        chain-sim against bench/baseline.c, then chain-analyze on 10^8 rows (bench-sim, bench-analyze)"
	@echo "make clean        remove $(OUT)/ and out-quick/ (not target/)"

build: $(BIN)/chain-sim $(BIN)/chain-analyze $(BIN)/chain-fit $(BIN)/chain-report

$(BIN)/chain-sim: $(SIM_SOURCES)
	$(CARGO) build --release -p chain-sim
	@touch $@

$(BIN)/chain-analyze: $(call crate-sources,chain-analyze)
	$(CARGO) build --release -p chain-analyze
	@touch $@

$(BIN)/chain-fit: $(call crate-sources,chain-fit)
	$(CARGO) build --release -p chain-fit
	@touch $@

$(BIN)/chain-report: $(call crate-sources,chain-report)
	$(CARGO) build --release -p chain-report
	@touch $@

trajectory: $(OUT)/trajectories/steel-n38-dw-19.parquet
	@echo "trajectory: $<  (inspect: $(BIN)/chain-sim check preset:steel-n38-dw-19)"

traj-%: $(OUT)/trajectories/%.parquet
	@echo "trajectory: $<"

# chain-sim writes to a temporary name and renames, so an interrupted run
# leaves nothing that Make would take for finished.
$(OUT)/trajectories/%.parquet: $(BIN)/chain-sim
	@mkdir -p $(@D)
	$(T0) $(BIN)/chain-sim run preset:$* -o $@ $(T1)

test:
	$(CARGO) test --workspace --release --features chain-analyze/polars

# The simulator against the C yardstick, then the analyses' single-pass
# throughput (arrow readers and polars lazy) on a 10^8-row trajectory.
bench: bench-sim bench-analyze

bench-sim:
	bash bench/run.sh

bench-analyze:
	CHAIN_ANALYZE_BENCH_ROWS=$${CHAIN_ANALYZE_BENCH_ROWS:-1e8} $(CARGO) bench -p chain-analyze --features polars

clean:
	rm -rf $(OUT) out-quick

include pipelines/figures.mk

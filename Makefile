# The chain toolkit. `make help` lists the targets.
#
#   make trajectory   the main job for now: simulate a paper preset to Parquet
#   make test         every test (what CI runs, through .ci/run)
#   make bench        ns per grain-step against a C velocity-Verlet yardstick

CARGO ?= cargo
BIN   := target/release
OUT   := out

# Rebuild the binaries only when a source, the materials or a preset changes.
SIM_SOURCES := $(shell find crates/chain-sim crates/chain-io -name '*.rs' -o -name Cargo.toml) \
               Cargo.toml data/materials.csv $(wildcard pipelines/presets/*.json)

.PHONY: help build test bench trajectory clean
.DEFAULT_GOAL := help

help:
	@echo "make trajectory   simulate preset steel-n38-dw-19 (N=38 steel, rubber walls, 1 s) to $(OUT)/trajectories/"
	@echo "make traj-NAME    simulate any preset (see: $(BIN)/chain-sim presets)"
	@echo "make test         run every test (release build)"
	@echo "make bench        benchmark chain-sim against bench/baseline.c"
	@echo "make clean        remove $(OUT)/ (not target/)"

build: $(BIN)/chain-sim

$(BIN)/chain-sim: $(SIM_SOURCES)
	$(CARGO) build --release -p chain-sim
	@touch $@

trajectory: $(OUT)/trajectories/steel-n38-dw-19.parquet
	@echo "trajectory: $<  (inspect: $(BIN)/chain-sim check preset:steel-n38-dw-19)"

traj-%: $(OUT)/trajectories/%.parquet
	@echo "trajectory: $<"

# chain-sim writes to a temporary name and renames, so an interrupted run
# leaves nothing that Make would take for finished.
$(OUT)/trajectories/%.parquet: $(BIN)/chain-sim
	@mkdir -p $(@D)
	$(BIN)/chain-sim run preset:$* -o $@

test:
	$(CARGO) test --workspace --release

bench:
	bash bench/run.sh

clean:
	rm -rf $(OUT)

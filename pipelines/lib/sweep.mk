# Sweeps (pipelines/sweeps/README.md): a JSON description of many runs,
# expanded by `chain-sim plan` into make rules, made like the figures: each
# stage behind $(LAUNCH), every output a real file written whole, a rerun
# makes only what is missing. Included by the Makefile after figures.mk
# (BIN, ANALYZE, STAGE, T0/T1, LOG_DIR, KERNEL, KERNEL_FLAG).
#
#   make sweep SWEEP=pipelines/sweeps/NAME.json   every file -> out/sweeps/NAME/
#   make plan  SWEEP=pipelines/sweeps/NAME.json   its cost first (PLAN_FLAGS='--cores 128')
#   SWEEP_DIR=DIR   another folder for its files
#   MAX_STEP_HOURS=H  the longest a job step may run (the cluster's limit;
#                   else the sweep's max_step_hours): longer ensembles are
#                   split into shards of members, one target and step each
#   NS_PER_GRAIN_STEP=NS  size those shards (and cost the plan) at this
#                   speed, e.g. measured on the cluster's nodes (default: the
#                   documented speed of each engine on KERNEL)
#   SHARD=K/N       only parts K, K+N, K+2N, ... (1-based; a part is a run or
#                   a shard of its members): N allocations, one
#                   `make sweep SHARD=k/N` each, for a sweep longer than one
#                   allocation may run

# The generated rules name only these variables (and LAUNCH, the
# Makefile's): their interface, pipelines/sweeps/README.md "The generated
# rules". Here they map onto the figures' own.
CHAIN_SIM       := $(BIN)/chain-sim
CHAIN_ANALYZE   := $(ANALYZE)
CHAIN_SIM_FLAGS  = $(KERNEL_FLAG)
THROUGH_FILE_STAGE := $(THROUGH_FILE)
STAGE_BEGIN      = $(T0)
STAGE_END        = $(T1)

ifneq ($(strip $(SWEEP)),)
SWEEP_NAME := $(basename $(notdir $(SWEEP)))
SWEEP_DIR  ?= $(OUT)/sweeps/$(SWEEP_NAME)
# A sweep's stages log their times to its own folder (SWEEP_DIR/log); the
# rules name their files without a trailing /.
SWEEP_TOP  := $(patsubst %/,%,$(SWEEP_DIR))
$(SWEEP_TOP)/%: LOG_DIR := $(SWEEP_TOP)/log
# How runs are split depends on the kernel and the limit: one set of rules
# per choice, so that changing one writes the rules anew.
SWEEP_SIZING := --kernel $(KERNEL)$(if $(MAX_STEP_HOURS), --max-step-hours $(MAX_STEP_HOURS))$(if \
    $(NS_PER_GRAIN_STEP), --ns-per-grain-step $(NS_PER_GRAIN_STEP))
SWEEP_MK   := $(SWEEP_DIR)/sweep.$(KERNEL)$(if $(MAX_STEP_HOURS),.$(MAX_STEP_HOURS)h)$(if \
    $(NS_PER_GRAIN_STEP),.$(NS_PER_GRAIN_STEP)ns).mk

# The rules of every run, written anew when the description or chain-sim
# changes (make then reads them and starts over). Rebuilding chain-sim does
# not rerun a sweep's stages: the tools are order-only prerequisites of its
# files (remove the files to redo them); a config file it runs is a real one.
# (`make plan` alone needs no rules.)
$(SWEEP_MK): $(SWEEP) $(BIN)/chain-sim
	@mkdir -p $(@D)
	$(BIN)/chain-sim plan $(SWEEP) --dir $(SWEEP_DIR) $(SWEEP_SIZING) --makefile $@
# `make sweep-rules`: only write them (and say where).
sweep-rules: $(SWEEP_MK)
	@echo $(SWEEP_MK)
ifneq ($(filter-out plan,$(or $(MAKECMDGOALS),plan)),)
include $(SWEEP_MK)
endif

ifdef SWEEP_RUNS
ifneq ($(strip $(SHARD)),)
SWEEP_SHARD := $(subst /, ,$(SHARD))
SWEEP_INDICES := $(shell k=$(word 1,$(SWEEP_SHARD)); n=$(word 2,$(SWEEP_SHARD)); \
    [ "$(words $(SWEEP_SHARD))" = 2 ] && [ "$$k" -ge 1 ] 2>/dev/null && [ "$$k" -le "$$n" ] && \
    seq "$$k" "$$n" $(SWEEP_RUNS))
ifeq ($(SWEEP_INDICES),)
$(error SHARD=$(SHARD): expected K/N with 1 <= K <= N (and K <= $(SWEEP_RUNS) runs))
endif
else
SWEEP_INDICES := $(shell seq 1 $(SWEEP_RUNS))
endif
endif
SWEEP_FILES = $(foreach i,$(SWEEP_INDICES),$(SWEEP_RUN_$(i)))

# No recipe, so that `make -q sweep SWEEP=...` says whether every file is made.
sweep: $(SWEEP_FILES)

plan: $(BIN)/chain-sim
	$(BIN)/chain-sim plan $(SWEEP) --dir $(SWEEP_DIR) $(SWEEP_SIZING) $(PLAN_FLAGS)
else
sweep plan sweep-rules:
	@echo "make $@: which sweep? make $@ SWEEP=pipelines/sweeps/NAME.json (pipelines/sweeps/README.md)" >&2; exit 2
endif

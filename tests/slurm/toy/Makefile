# A toy pipeline in the shape of pipelines/figures.mk, for tests/slurm/smoke.sh:
# N independent "runs" (part-I.txt), then one "analysis" of all of them
# (sum.txt). Every stage command goes through $(LAUNCH): empty runs it here,
#   make -j8 LAUNCH='srun -N1 -n1 --exclusive' OUT=...
# inside an allocation runs each as its own job step.
#
#   PARTS      how many parts (default 6)
#   STAGE_S    seconds each part sleeps (default 2), to see steps overlap
#   SLOW       a part number that sleeps SLOW_S seconds instead (a target to
#              cancel or time out); SLOW_S defaults to 300
#   OUT        output folder (default target/slurm-toy, ignored by git)

LAUNCH  ?=
OUT     ?= target/slurm-toy
PARTS   ?= 6
STAGE_S ?= 2
SLOW    ?=
SLOW_S  ?= 300

SHELL := bash
.SHELLFLAGS := -eu -o pipefail -c
.DELETE_ON_ERROR:

here := $(dir $(lastword $(MAKEFILE_LIST)))
ids  := $(shell seq 1 $(PARTS))

all: $(OUT)/sum.txt

# part-I.txt holds only the result (I squared), identical wherever it ran;
# part-I.meta holds where and when (job, step, CPU mask, start/end times).
$(OUT)/part-%.txt:
	@mkdir -p $(@D)
	$(LAUNCH) bash $(here)stage.sh $* $(if $(filter $*,$(SLOW)),$(SLOW_S),$(STAGE_S)) $@

$(OUT)/sum.txt: $(ids:%=$(OUT)/part-%.txt)
	$(LAUNCH) bash $(here)sum.sh $@ $^

.PHONY: all

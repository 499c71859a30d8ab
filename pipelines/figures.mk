# The figure pipelines: `make fig1` ... `make fig11`, `make report`, `make all`.
# Included by the Makefile (which sets SHELL := bash, .SHELLFLAGS := -eu -o
# pipefail -c and .DELETE_ON_ERROR). Every target is a real file, so a second
# `make` reruns nothing; `make -j2` runs two stages at once.
#
# Where things go (FOUT = out, or out-quick with QUICK=1):
#   FOUT/ensembles/PRESET.parquet     the long runs of Figs. 3-8, 11 and 13, MEMBERS
#                                     realisations each (chain-sim run --members),
#                                     that 5-7 analyses read in one pass; only
#                                     with KEEP_ENSEMBLES=1 (QUICK's default: CI
#                                     compares them), else never written: their
#                                     analyses run in the simulator's process
#                                     (chain-sim run --analyze)
#   FOUT/trajectories/toy-*.parquet   the toy models' runs (Figs. 9, 10; one each)
#   FOUT/figN/trajectory-*.parquet    the short early-time runs of the heatmaps
#                                     (Figs. 1, 2), kept for inspection
#   FOUT/figN/*.parquet, *.json       analysis tables (one row per member), fit
#                                     results, figures
#   FOUT/figN/mean/*.parquet          those tables reduced over the members
#                                     (chain-analyze ensemble: C_mean, C_std, C_sem)
#   FOUT/report/index.html            the page
#   FOUT/log/stages.txt               seconds per stage (appended)
# The N sweeps (one analysis each) go the same way: through-file.sh 'chain-sim ... -o -' chain-analyze ... -.
#
# QUICK=1: short runs, small sweeps and ensembles, for CI (docs/guide.md).
# MEMBERS=K: the realisations of every run of Figs. 3-8 and 11 (default 32;
# 4 with QUICK=1); at least 2 (the figures draw their spread).
# FOUT=DIR on the command line puts the figures' files in DIR instead (the
# Slurm test builds QUICK=1 into its own folder and compares it with out-quick/).
#
# Every stage command runs behind $(LAUNCH) (the Makefile: empty = here; an
# srun line = one Slurm step per stage). A run into a temporary file and
# the analysis of it are one stage: $(THROUGH_FILE) runs both, so the
# launcher wraps both commands.

# KERNEL=exact: every run on the exact kernel, bit-identical on every machine
# (the default for QUICK=1, whose numbers CI compares with a committed
# summary); KERNEL=fastest: avx512 where the CPU has AVX-512F, else avx2
# where it has AVX2 and FMA (`chain-sim kernels`); KERNEL=avx2, avx512 or
# portable: that kernel (an error where the CPU lacks it), e.g. the AVX2
# kernel on an AVX-512 host, the nearest it comes to an AVX2-only one.
ifeq ($(QUICK),1)
KERNEL ?= exact
else
KERNEL ?= fastest
endif
ifneq ($(filter-out fastest exact portable avx2 avx512,$(KERNEL))$(word 2,$(KERNEL)),)
$(error KERNEL=$(KERNEL): expected one of fastest, exact, portable, avx2, avx512)
endif
export KERNEL

# THREADS: the kernel threads of each run (chain-sim run --threads), by
# default this machine's CPUs over make's -j (at least 1; plain make: every
# CPU, -j without a number: 1), so that the stages make runs at once share
# the cores instead of each taking all of them (docs/benchmarks.md has the
# measurement). THREADS=0 leaves each run chain-sim's default (every CPU).
# Expanded in each recipe: MAKEFLAGS holds -jN there, not while parsing.
CPUS      := $(shell nproc)
make-j     = $(filter -j%,$(MAKEFLAGS))
make-jobs  = $(if $(make-j),$(or $(patsubst -j%,%,$(make-j)),$(CPUS)),1)
THREADS   ?= $(shell echo $$(( $(CPUS) / $(make-jobs) > 0 ? $(CPUS) / $(make-jobs) : 1 )))
export THREADS

ANALYZE := $(BIN)/chain-analyze
FIT     := pipelines/lib/fit.sh
REPORT  := $(BIN)/chain-report
SIM     := pipelines/lib/sim.sh
THROUGH_FILE := pipelines/lib/through-file.sh
export BIN

ALL_DW  := 0.0041 0.0071 0.05 0.5 5 10 19 30 50 75
ALL_HOM := diamond quartz boron-carbide magnesium-oxide pyrex stainless-steel \
           red-oak-wood plutonium polyurethane-ii pvc polyurethane-iii polyurethane-i \
           teflon parylene-teflon-ptfe cork polyolefin-elastomer rubber-hard silicone-rubber

# Long runs (the steel clock; sim.sh scales both exactly for other
# materials): T_LONG us, a sample every S_LONG us (the presets' 10 us).
ifeq ($(QUICK),1)
FOUT     := out-quick
# 50 000 us: the |v_max| relaxation of the N = 38 chain happens 20-50 ms in.
T_LONG   := 50000
MEMBERS  ?= 4
DW       := 0.0071 5 19 75
HOM      := diamond stainless-steel pvc silicone-rubber
SWEEP_N  := 010 020 038
else
FOUT     := out
# 1 s, as the presets (the paper's "deep in QEQ" is the last 10 %).
T_LONG   := 1000000
MEMBERS  ?= 32
DW       := $(ALL_DW)
HOM      := $(ALL_HOM)
SWEEP_N  := 010 020 038 080 160 320
endif
S_LONG    := 10
T_LONG_US := $(T_LONG)
ifneq ($(filter-out 0 1,$(MEMBERS)),$(MEMBERS))
$(error MEMBERS=$(MEMBERS): the figures need an ensemble of at least 2 members)
endif

# Heatmaps (Figs. 1, 2): the first 10 000 us on the steel clock, a sample every 2 us.
T_EARLY := 10000
S_EARLY := 2
FIG1_DW  := 0.0071 5 19 75
FIG2_HOM := diamond stainless-steel pvc silicone-rubber
# Fig. 3 panels
DW_HARD  := $(filter 0.0041 0.0071 0.05 0.5,$(DW))
DW_SOFT  := $(filter 5 10 19 30 50 75,$(DW))
HOM_HARD := $(filter diamond quartz boron-carbide magnesium-oxide pyrex stainless-steel red-oak-wood plutonium,$(HOM))
HOM_SOFT := $(filter-out $(HOM_HARD),$(HOM))
# Last 10 % of the steel runs (impulse line)
T_LAST10 := $(shell awk 'BEGIN { print 0.9 * $(T_LONG_US) }')
# κ(t) = κ∞ + A t^-b is fitted from this fraction of the run on (chain-fit
# kappa-tail): the last 90 % of 1 s; QUICK's 50 ms runs show no plateau
# before 30 % of the run (chain-fit refuses an exponent at its scan's edge).
KAPPA_TAIL_FROM := $(if $(filter 1,$(QUICK)),0.3,0.1)

# the ensembles of MEMBERS realisations of Figs. 3-8 and 11
traj-dw  = $(FOUT)/ensembles/steel-n38-dw-$(1).parquet
traj-hom = $(FOUT)/ensembles/homogeneous-n38-$(1).parquet

# Each stage logs its wall time to LOG_DIR/stages.txt (FOUT/log; a sweep's
# own log folder for its files).
LOG_DIR = $(FOUT)/log
T0 = @mkdir -p $(@D) $(LOG_DIR); t0=$$(date +%s.%N); set -x;
T1 = ; { set +x; } 2>/dev/null; awk -v a=$$t0 -v b=$$(date +%s.%N) 'BEGIN { printf "%8.2f  %s\n", b - a, "$@" }' >> $(LOG_DIR)/stages.txt

comma := ,
empty :=
space := $(empty) $(empty)

FIGURES := fig1 fig2 fig3 fig4 fig5 fig6 fig7 fig8 fig9 fig10 fig11 fig12 fig13
# the figure stems on the page
STEMS := fig1 fig2 fig3 fig4 fig5a fig5bd fig5c fig6a fig6b fig6d fig7 fig7cd fig8 fig9 fig10 fig11 fig12 fig13

.PHONY: all report figures $(FIGURES) quick

# A figure's caption is the text of CAPTIONS/STEM.txt for its sidecar
# STEM.json (a prerequisite of it, below SIDECARS): one paragraph, its lines
# joined by one space, @MEMBERS@, @T_EARLY@ and @KAPPA_TAIL_FROM@ this
# build's values; it reaches the shell in single quotes (sq). Make does not
# expand the text it reads, so a caption may hold any character.
CAPTIONS := pipelines/captions
define newline


endef
sq = '$(subst ','\'',$(1))'
caption-text = $(subst @MEMBERS@,$(MEMBERS),$(subst @T_EARLY@,$(T_EARLY),$(subst @KAPPA_TAIL_FROM@,$(KAPPA_TAIL_FROM),$(subst $(newline),$(space),$(file <$(1))))))
# caption-arg FILE,TEXT: --caption 'TEXT', or make stops naming FILE.
caption-arg = $(if $(strip $(2)),,$(error $(1): empty or missing; expected the caption's text))$(if $(findstring @,$(2)),$(error $(1): an @ other than @MEMBERS@$(comma) @T_EARLY@ or @KAPPA_TAIL_FROM@))--caption $(call sq,$(2))
caption = $(call caption-arg,$(CAPTIONS)/$(basename $(@F)).txt,$(call caption-text,$(CAPTIONS)/$(basename $(@F)).txt))

# ---------------------------------------------------------------- runs

# Long runs (several analyses each): ensembles of MEMBERS realisations,
# T_LONG us sampled every S_LONG us on the steel clock. The figures make
# them inside their analyses' stage (ens-rule below); this rule makes one
# on its own (make out/ensembles/PRESET.parquet), kept.
ens-run = pipelines/lib/resumable.sh $(2) $(SIM) $(1) $(T_LONG) $(S_LONG) --members $(MEMBERS) -o $(2)
ens-analyzed = $(SIM) $(1) $(T_LONG) $(S_LONG) --members $(MEMBERS)
$(FOUT)/ensembles/%.parquet: $(BIN)/chain-sim
	$(T0) $(LAUNCH) $(call ens-run,$*,$@) $(T1)
# The toys run their preset (100 000 us). Full mode: the Makefile's
# $(OUT)/trajectories rule (the presets as they are).
ifneq ($(FOUT),$(OUT))
$(FOUT)/trajectories/%.parquet: $(BIN)/chain-sim
	$(T0) $(LAUNCH) pipelines/lib/resumable.sh $@ $(SIM) $* - - -o $@ $(T1)
endif

# Early-time heatmap runs, kept for inspection.
$(FOUT)/fig1/trajectory-dw%.parquet: $(BIN)/chain-sim
	$(T0) $(LAUNCH) $(SIM) steel-n38-dw-$* $(T_EARLY) $(S_EARLY) -o $@ $(T1)
$(FOUT)/fig2/trajectory-%.parquet: $(BIN)/chain-sim
	$(T0) $(LAUNCH) $(SIM) homogeneous-n38-$* $(T_EARLY) $(S_EARLY) -o $@ $(T1)

# ---------------------------------------------------------------- Fig. 1, 2, 9: heatmaps

$(FOUT)/fig1/ke-dw%.parquet: $(FOUT)/fig1/trajectory-dw%.parquet $(ANALYZE)
	$(T0) $(LAUNCH) $(ANALYZE) ke-density $< -o $@ $(T1)
$(FOUT)/fig2/ke-%.parquet: $(FOUT)/fig2/trajectory-%.parquet $(ANALYZE)
	$(T0) $(LAUNCH) $(ANALYZE) ke-density $< -o $@ $(T1)
$(FOUT)/fig9/ke-n39.parquet: $(FOUT)/trajectories/toy-n39-3-rubber.parquet $(ANALYZE)
	$(T0) $(LAUNCH) $(ANALYZE) ke-density $< --normalize kick -o $@ $(T1)
$(FOUT)/fig9/ke-n40.parquet: $(FOUT)/trajectories/toy-n40-4-rubber.parquet $(ANALYZE)
	$(T0) $(LAUNCH) $(ANALYZE) ke-density $< --normalize kick -o $@ $(T1)

KE_FIG1 := $(foreach d,$(FIG1_DW),$(FOUT)/fig1/ke-dw$(d).parquet)
KE_FIG2 := $(foreach m,$(FIG2_HOM),$(FOUT)/fig2/ke-$(m).parquet)

$(FOUT)/fig1/fig1.json: $(KE_FIG1) $(REPORT)
	$(T0) $(LAUNCH) $(REPORT) heatmap $(KE_FIG1) --label-from dw \
	    --title "Fig. 1: kinetic energy density, steel grains (N = 38, D_g = 0.0071) between soft walls" \
	    $(caption) \
	    -o $(FOUT)/fig1/fig1 $(T1)
$(FOUT)/fig2/fig2.json: $(KE_FIG2) $(REPORT)
	$(T0) $(LAUNCH) $(REPORT) heatmap $(KE_FIG2) --label-from material \
	    --title "Fig. 2: kinetic energy density, homogeneous chains (N = 38, D_w = D_g = D)" \
	    $(caption) \
	    -o $(FOUT)/fig2/fig2 $(T1)
$(FOUT)/fig9/fig9.json: $(FOUT)/fig9/ke-n39.parquet $(FOUT)/fig9/ke-n40.parquet $(REPORT)
	$(T0) $(LAUNCH) $(REPORT) heatmap label:"3 soft grains, N = 39" $(FOUT)/fig9/ke-n39.parquet \
	    label:"4 soft grains, N = 40" $(FOUT)/fig9/ke-n40.parquet --letters bd \
	    --colorbar-label "kinetic energy / E_kick" \
	    --title "Fig. 9: toy models, hard-rubber grains of half radius in a steel chain, rubber walls" \
	    $(caption) \
	    -o $(FOUT)/fig9/fig9 $(T1)

# ---------------------------------------------------------------- per-run analyses

# One stage per ensemble (pipelines/lib/fanout.sh): the run and `chain-analyze
# many`'s analyses, which write the tables below (a grouped target).
# KEEP_ENSEMBLES=0 (full mode's default) runs them in the simulator's
# process (chain-sim run --analyze), fed every frame as it is made: no
# trajectory is written (29 kept ensembles of 32 members over 1 s would
# need ≈ 56 GB; written and read through a temporary file they cost a
# third of the stages' CPU). KEEP_ENSEMBLES=1 (QUICK's default: CI
# compares them) writes FOUT/ensembles/PRESET.parquet first, which `many`
# then reads. A kept ensemble newer than
# chain-sim is read instead of run again. (The run is inside the stage,
# not a target of its own, because make starts every runnable prerequisite
# before the stages waiting on the first: all 29 ensembles would exist at
# once.)
KEEP_ENSEMBLES ?= $(if $(filter 1,$(QUICK)),1,0)
ifneq ($(filter-out 0 1,$(KEEP_ENSEMBLES)),)
$(error KEEP_ENSEMBLES=$(KEEP_ENSEMBLES): expected 0 or 1)
endif
ERGODICITY := dw19 stainless-steel
ENERGY     := dw19

# ens-tables KEY: the tables of one ensemble (KEY: dwD or a material);
# ens-options KEY,FLUCTUATION-OPTIONS: chain-analyze many's options that
# write them; ens-rule KEY,ENSEMBLE,PRESET,FLUCTUATION-OPTIONS: the stage.
ens-tables = $(FOUT)/fig3/vmax-$(1).parquet $(FOUT)/fig5/fluctuation-$(1).parquet \
             $(FOUT)/fig6/vel-$(1).parquet $(FOUT)/fig7/contacts-$(1).parquet $(FOUT)/fig7/impulse-$(1).parquet \
             $(if $(filter $(1),$(ENERGY)),$(FOUT)/fig5/energy-$(1).parquet) \
             $(if $(filter $(1),$(ERGODICITY)),$(FOUT)/fig13/ergodicity-$(1).parquet)
ens-options = --vmax $(FOUT)/fig3/vmax-$(1).parquet \
              --fluctuation $(FOUT)/fig5/fluctuation-$(1).parquet $(2) \
              --velocities $(FOUT)/fig6/vel-$(1).parquet \
              --contacts $(FOUT)/fig7/contacts-$(1).parquet \
              --impulse $(FOUT)/fig7/impulse-$(1).parquet \
              $(if $(filter $(1),$(ENERGY)),--energy $(FOUT)/fig5/energy-$(1).parquet) \
              $(if $(filter $(1),$(ERGODICITY)),--ergodicity $(FOUT)/fig13/ergodicity-$(1).parquet --ergodicity-from-us 20000 --ergodicity-energy kinetic)
define ens-rule
$(call ens-tables,$(1)) &: $(BIN)/chain-sim $(ANALYZE)
	@mkdir -p $(FOUT)/ensembles $(FOUT)/fig3 $(FOUT)/fig5 $(FOUT)/fig6 $(FOUT)/fig7 $(FOUT)/fig13
	$$(T0) $$(LAUNCH) pipelines/lib/fanout.sh $(KEEP_ENSEMBLES) $(2) '$(call ens-run,$(3),$(2))' '$(call ens-analyzed,$(3))' $(call ens-options,$(1),$(4)) $$(T1)
endef
# steel N = 38 with wall prefactor D_w
$(foreach d,$(DW),$(eval $(call ens-rule,dw$(d),$(call traj-dw,$(d)),steel-n38-dw-$(d),)))
# homogeneous N = 38 of material M (κ's window, 100 µs on the steel clock,
# scales with the clock factor: exact to 17 digits)
$(foreach m,$(HOM),$(eval $(call ens-rule,$(m),$(call traj-hom,$(m)),homogeneous-n38-$(m),--fluctuation-tau-us $$$$(pipelines/lib/steel-time.sh homogeneous-n38-$(m) 100))))

# N sweeps: fluctuation alone, which reads each member's K and nothing of
# the grains, so the run writes its energy series (--energies-only: K and
# V per member and sample, N times fewer rows than the trajectory, the
# same table byte for byte) into an unlinked temporary file in TMPDIR,
# which the analysis then reads (pipelines/lib/through-file.sh: gone
# however the stage ends). An N = 320 ensemble of 32 members is 3.2·10⁶
# rows, ≈ 90 MB; its trajectory would be 1.0·10⁹ rows, ≈ 15 GB, whose
# writing and reading took a third of the stage.
$(FOUT)/fig5/fluct-dw19-n%.parquet: $(BIN)/chain-sim $(ANALYZE)
	$(T0) $(LAUNCH) $(THROUGH_FILE) "$(SIM) sweep-dw19-n$* $(T_LONG) $(S_LONG) --members $(MEMBERS) --energies-only -o -" $(ANALYZE) fluctuation - -o $@ $(T1)
$(FOUT)/fig5/fluct-steel-n%.parquet: $(BIN)/chain-sim $(ANALYZE)
	$(T0) $(LAUNCH) $(THROUGH_FILE) "$(SIM) sweep-steel-n$* $(T_LONG) $(S_LONG) --members $(MEMBERS) --energies-only -o -" $(ANALYZE) fluctuation - -o $@ $(T1)

# Per-member tables reduced over the members (mean, std, sem at every key).
$(FOUT)/fig3/mean/%.parquet: $(FOUT)/fig3/%.parquet $(ANALYZE)
	$(T0) $(LAUNCH) $(ANALYZE) ensemble $< -o $@ $(T1)
$(FOUT)/fig5/mean/%.parquet: $(FOUT)/fig5/%.parquet $(ANALYZE)
	$(T0) $(LAUNCH) $(ANALYZE) ensemble $< -o $@ $(T1)

# toy models: DCT of v^2 of a soft grain over the first 100 000 us
$(FOUT)/fig10/spectrum-n39.parquet: $(FOUT)/trajectories/toy-n39-3-rubber.parquet $(ANALYZE)
	$(T0) $(LAUNCH) $(ANALYZE) spectrum $< --grain 19 --to-us 100000 -o $@ $(T1)
$(FOUT)/fig10/spectrum-n40.parquet: $(FOUT)/trajectories/toy-n40-4-rubber.parquet $(ANALYZE)
	$(T0) $(LAUNCH) $(ANALYZE) spectrum $< --grain 21 --to-us 100000 -o $@ $(T1)

# ---------------------------------------------------------------- fits

# erfc over the whole run, of the per-member table (chain-fit fits the
# ensemble: the mean series, errors from the members' scatter).
$(FOUT)/fig4/erfc-%.json: $(FOUT)/fig3/vmax-%.parquet $(BIN)/chain-fit
	$(T0) $(LAUNCH) $(FIT) erfc $< -o $@ $(T1)
$(FOUT)/fig6/maxwell-%.json: $(FOUT)/fig6/vel-%.parquet $(BIN)/chain-fit
	$(T0) $(LAUNCH) $(FIT) maxwell --zero-mean $< -o $@ $(T1)
$(FOUT)/fig7/impulse-line-dw19.json: $(FOUT)/fig7/impulse-dw19.parquet $(BIN)/chain-fit
	$(T0) $(LAUNCH) $(FIT) line $< --range $(T_LAST10): -o $@ $(T1)
$(FOUT)/fig5/kappa-tail-dw5.json: $(FOUT)/fig5/fluctuation-dw5.parquet $(BIN)/chain-fit
	$(T0) $(LAUNCH) $(FIT) kappa-tail $< --late-fraction $(KAPPA_TAIL_FROM) -o $@ $(T1)

VMAX_DW      := $(foreach d,$(DW),$(FOUT)/fig3/vmax-dw$(d).parquet)
VMAX_HOM     := $(foreach m,$(HOM),$(FOUT)/fig3/vmax-$(m).parquet)
VMEAN_DW     := $(foreach d,$(DW),$(FOUT)/fig3/mean/vmax-dw$(d).parquet)
VMEAN_HOM    := $(foreach m,$(HOM),$(FOUT)/fig3/mean/vmax-$(m).parquet)
FMEAN_DW     := $(foreach d,$(DW),$(FOUT)/fig5/mean/fluctuation-dw$(d).parquet)
ERFC_DW      := $(foreach d,$(DW),$(FOUT)/fig4/erfc-dw$(d).json)
ERFC_HOM     := $(foreach m,$(HOM),$(FOUT)/fig4/erfc-$(m).json)
FLUCT_DW     := $(foreach d,$(DW),$(FOUT)/fig5/fluctuation-dw$(d).parquet)
FLUCT_HOM    := $(foreach m,$(HOM),$(FOUT)/fig5/fluctuation-$(m).parquet)
FLUCT_N_DW19 := $(foreach n,$(SWEEP_N),$(FOUT)/fig5/fluct-dw19-n$(n).parquet)
FLUCT_N_STEEL:= $(foreach n,$(SWEEP_N),$(FOUT)/fig5/fluct-steel-n$(n).parquet)
# The N sweeps' stages in the order make should start them: the largest N
# of both series first (the N = 320 stages take about half of fig5), so
# that the short ones fill the other job slot at the end instead of one
# long stage running alone on one kernel thread while the other CPU idles.
reverse = $(if $(1),$(call reverse,$(wordlist 2,$(words $(1)),$(1))) $(firstword $(1)))
FLUCT_N_LONGEST_FIRST := $(foreach n,$(call reverse,$(SWEEP_N)),$(FOUT)/fig5/fluct-dw19-n$(n).parquet $(FOUT)/fig5/fluct-steel-n$(n).parquet)
VEL_DW       := $(foreach d,$(DW),$(FOUT)/fig6/vel-dw$(d).parquet)
VEL_HOM      := $(foreach m,$(HOM),$(FOUT)/fig6/vel-$(m).parquet)
MAXWELL_DW   := $(foreach d,$(DW),$(FOUT)/fig6/maxwell-dw$(d).json)
MAXWELL_HOM  := $(foreach m,$(HOM),$(FOUT)/fig6/maxwell-$(m).json)
CONTACTS_DW  := $(foreach d,$(DW),$(FOUT)/fig7/contacts-dw$(d).parquet)
CONTACTS_HOM := $(foreach m,$(HOM),$(FOUT)/fig7/contacts-$(m).parquet)
IMPULSE_DW   := $(foreach d,$(DW),$(FOUT)/fig7/impulse-dw$(d).parquet)
IMPULSE_HOM  := $(foreach m,$(HOM),$(FOUT)/fig7/impulse-$(m).parquet)

# points across runs (chain-fit collect), then a fit through them
# (the erfc fits that converged: chain-fit writes "converged": true/false)
converged = $$(grep -l '"converged": *true' $(1))
$(FOUT)/fig4/sigma-hom.parquet: $(ERFC_HOM) $(BIN)/chain-fit
	$(T0) $(LAUNCH) $(BIN)/chain-fit collect --x rho-d --y /parameters/sigma_us/value --err /parameters/sigma_us/stderr $(call converged,$(ERFC_HOM)) -o $@ $(T1)
$(FOUT)/fig4/tau-hom.parquet: $(ERFC_HOM) $(BIN)/chain-fit
	$(T0) $(LAUNCH) $(BIN)/chain-fit collect --x rho-d --y /parameters/tau_star_us/value --err /parameters/tau_star_us/stderr $(call converged,$(ERFC_HOM)) -o $@ $(T1)
$(FOUT)/fig5/kappa-n-dw19.parquet: $(FLUCT_N_DW19) $(BIN)/chain-fit
	$(T0) $(LAUNCH) $(BIN)/chain-fit collect --x n --y /kappa_final --err /across_members/kappa_final/sem $(FLUCT_N_DW19) -o $@ $(T1)
$(FOUT)/fig5/kappa-n-steel.parquet: $(FLUCT_N_STEEL) $(BIN)/chain-fit
	$(T0) $(LAUNCH) $(BIN)/chain-fit collect --x n --y /kappa_final --err /across_members/kappa_final/sem $(FLUCT_N_STEEL) -o $@ $(T1)
$(FOUT)/fig8/delta32-hom.parquet: $(IMPULSE_HOM) $(BIN)/chain-fit
	$(T0) $(LAUNCH) $(BIN)/chain-fit collect --x rho-d --y /delta32_right_mm3_2 $(IMPULSE_HOM) -o $@ $(T1)
$(FOUT)/fig8/delta32-dw.parquet: $(IMPULSE_DW) $(BIN)/chain-fit
	$(T0) $(LAUNCH) $(BIN)/chain-fit collect --x rho-dw --y /delta32_right_mm3_2 $(IMPULSE_DW) -o $@ $(T1)

$(FOUT)/fig4/sigma-vs-rhod.json: $(FOUT)/fig4/sigma-hom.parquet $(BIN)/chain-fit
	$(T0) $(LAUNCH) $(FIT) powerlaw $< --x x --y y --err err -o $@ $(T1)
$(FOUT)/fig4/tau-vs-rhod.json: $(FOUT)/fig4/tau-hom.parquet $(BIN)/chain-fit
	$(T0) $(LAUNCH) $(FIT) powerlaw $< --x x --y y --err err -o $@ $(T1)
$(FOUT)/fig5/kappa-vs-n-dw19.json: $(FOUT)/fig5/kappa-n-dw19.parquet $(BIN)/chain-fit
	$(T0) $(LAUNCH) $(FIT) powerlaw $< --x x --y y --err err -o $@ $(T1)
$(FOUT)/fig5/kappa-vs-n-steel.json: $(FOUT)/fig5/kappa-n-steel.parquet $(BIN)/chain-fit
	$(T0) $(LAUNCH) $(FIT) powerlaw $< --x x --y y --err err -o $@ $(T1)
$(FOUT)/fig8/delta32-homogeneous.json: $(FOUT)/fig8/delta32-hom.parquet $(BIN)/chain-fit
	$(T0) $(LAUNCH) $(FIT) powerlaw $< --x x --y y -o $@ $(T1)
$(FOUT)/fig8/delta32-soft.json: $(FOUT)/fig8/delta32-dw.parquet $(BIN)/chain-fit
	$(T0) $(LAUNCH) $(FIT) quadratic $< --x x --y y -o $@ $(T1)

# ---------------------------------------------------------------- Figs. 3-8, 10

# Fig. 3 on a logarithmic time axis: the SW -> QEQ transition (10-50 ms on
# the steel clock) gets its own decade, and the whole run stays in view (a
# first-50-ms panel beside each full one would double the panels and cut
# the soft-wall and soft-material curves, whose transition is later).
$(FOUT)/fig3/fig3.json: $(VMEAN_DW) $(VMEAN_HOM) $(REPORT)
	$(T0) $(LAUNCH) $(REPORT) series --label-from dw --x-scale log \
	    --y-col vmax_mm_per_us_mean --band-col vmax_mm_per_us_std \
	    panel:"steel grains, harder walls" $(DW_HARD:%=$(FOUT)/fig3/mean/vmax-dw%.parquet) \
	    panel:"steel grains, soft walls" $(DW_SOFT:%=$(FOUT)/fig3/mean/vmax-dw%.parquet) \
	    panel:"homogeneous, ρD ≤ 0.3" $(foreach m,$(HOM_HARD),label:$(m) $(FOUT)/fig3/mean/vmax-$(m).parquet) \
	    panel:"homogeneous, ρD > 0.3" $(foreach m,$(HOM_SOFT),label:$(m) $(FOUT)/fig3/mean/vmax-$(m).parquet) \
	    --title "Fig. 3: speed of the fastest grain, N = 38" \
	    $(caption) \
	    -o $(FOUT)/fig3/fig3 $(T1)

$(FOUT)/fig4/fig4.json: $(ERFC_DW) $(ERFC_HOM) $(FOUT)/fig4/sigma-vs-rhod.json $(FOUT)/fig4/tau-vs-rhod.json $(REPORT)
	$(T0) $(LAUNCH) $(REPORT) scatter \
	    panel:"σ, steel grains" y:/parameters/sigma_us/value err:/parameters/sigma_us/stderr $(call converged,$(ERFC_DW)) \
	    panel:"τ*, steel grains" y:/parameters/tau_star_us/value err:/parameters/tau_star_us/stderr $(call converged,$(ERFC_DW)) \
	    panel:"σ, homogeneous" x:rho-d y:/parameters/sigma_us/value err:/parameters/sigma_us/stderr $(call converged,$(ERFC_HOM)) fit:$(FOUT)/fig4/sigma-vs-rhod.json slope:0.4 \
	    panel:"τ*, homogeneous" x:rho-d y:/parameters/tau_star_us/value err:/parameters/tau_star_us/stderr $(call converged,$(ERFC_HOM)) fit:$(FOUT)/fig4/tau-vs-rhod.json slope:0.4 \
	    --title "Fig. 4: erfc fits (Eq. 4) of |v_max|(t)" \
	    $(caption) \
	    -o $(FOUT)/fig4/fig4 $(T1)

FIG5_FITS := $(FOUT)/fig5/kappa-vs-n-dw19.json $(FOUT)/fig5/kappa-vs-n-steel.json $(FOUT)/fig5/kappa-tail-dw5.json $(FOUT)/fig5/energy-dw19.parquet
$(FOUT)/fig5/fig5a.json: $(FMEAN_DW) $(FOUT)/fig5/kappa-tail-dw5.json $(REPORT)
	$(T0) $(LAUNCH) $(REPORT) kappa $(FMEAN_DW) fit:$(FOUT)/fig5/kappa-tail-dw5.json --label-from dw \
	    --y-col kappa_mean --band-col kappa_std \
	    --title "Fig. 5(a): running kinetic-energy fluctuation κ(t), steel grains, N = 38" \
	    $(caption) \
	    -o $(FOUT)/fig5/fig5a $(T1)
# κ at the end against N: Eq. (6) (the mean of per-window σ_K, the paper's
# κ, with its fit and the −1/2 guide) beside the RMS of σ_K over the same
# late windows, and the equilibrium κ_eq(N) they are measured against.
KAPPA_EQ6 := 'series:Eq. (6): mean of σ_K' y:/kappa_final err:/across_members/kappa_final/sem
KAPPA_RMS := 'series:RMS of σ_K' y:/across_members/sigma_k_rms_late/mean err:/across_members/sigma_k_rms_late/sem
$(FOUT)/fig5/fig5bd.json: $(FLUCT_N_LONGEST_FIRST) $(FOUT)/fig5/kappa-vs-n-dw19.json $(FOUT)/fig5/kappa-vs-n-steel.json $(REPORT)
	$(T0) $(LAUNCH) $(REPORT) scatter --x n --letters bd \
	    panel:"steel grains, rubber walls (D_w = 19)" $(KAPPA_EQ6) $(FLUCT_N_DW19) $(KAPPA_RMS) $(FLUCT_N_DW19) \
	    fit:$(FOUT)/fig5/kappa-vs-n-dw19.json slope:-0.5 theory:kappa-eq \
	    panel:"homogeneous steel" $(KAPPA_EQ6) $(FLUCT_N_STEEL) $(KAPPA_RMS) $(FLUCT_N_STEEL) \
	    fit:$(FOUT)/fig5/kappa-vs-n-steel.json slope:-0.5 theory:kappa-eq \
	    --title "Fig. 5(b), (d): κ(t → ∞) against N" \
	    $(caption) \
	    -o $(FOUT)/fig5/fig5bd $(T1)
$(FOUT)/fig5/fig5c.json: $(FLUCT_HOM) $(REPORT)
	$(T0) $(LAUNCH) $(REPORT) scatter --x rho-d --y /kappa_final --err /across_members/kappa_final/sem --letters c $(FLUCT_HOM) \
	    --title "Fig. 5(c): κ(t → ∞), homogeneous chains, N = 38" \
	    $(caption) \
	    -o $(FOUT)/fig5/fig5c $(T1)

$(FOUT)/fig6/fig6a.json: $(FOUT)/fig6/vel-dw19.parquet $(FOUT)/fig6/maxwell-dw19.json $(FOUT)/fig6/vel-stainless-steel.parquet $(FOUT)/fig6/maxwell-stainless-steel.json $(REPORT)
	$(T0) $(LAUNCH) $(REPORT) hist --letters ac \
	    panel:"steel grains, D_w = 19" $(FOUT)/fig6/vel-dw19.parquet fit:$(FOUT)/fig6/maxwell-dw19.json \
	    panel:"homogeneous steel" $(FOUT)/fig6/vel-stainless-steel.parquet fit:$(FOUT)/fig6/maxwell-stainless-steel.json \
	    --title "Fig. 6(a), (c): velocity distributions deep in quasi-equilibrium" \
	    $(caption) \
	    -o $(FOUT)/fig6/fig6a $(T1)
$(FOUT)/fig6/fig6b.json: $(MAXWELL_DW) $(VEL_DW) $(REPORT)
	$(T0) $(LAUNCH) $(REPORT) means --x dw --letters b \
	    series:"⟨Σ m v²/2⟩" y:/mean_kinetic_mg_mm2_per_us2 $(VEL_DW) \
	    series:"N k_BT/2" y:/derived/kinetic_from_t_mg_mm2_per_us2/value err:/derived/kinetic_from_t_mg_mm2_per_us2/stderr $(MAXWELL_DW) \
	    --title "Fig. 6(b): kinetic energy from T and from the velocities, steel grains" \
	    $(caption) \
	    -o $(FOUT)/fig6/fig6b $(T1)
$(FOUT)/fig6/fig6d.json: $(MAXWELL_HOM) $(VEL_HOM) $(REPORT)
	$(T0) $(LAUNCH) $(REPORT) scatter --x rho-d --letters d \
	    series:"⟨Σ m v²/2⟩" y:/mean_kinetic_mg_mm2_per_us2 $(VEL_HOM) \
	    series:"N k_BT/2" y:/derived/kinetic_from_t_mg_mm2_per_us2/value err:/derived/kinetic_from_t_mg_mm2_per_us2/stderr $(MAXWELL_HOM) \
	    --title "Fig. 6(d): kinetic energy from T and from the velocities, homogeneous chains" \
	    $(caption) \
	    -o $(FOUT)/fig6/fig6d $(T1)

$(FOUT)/fig7/fig7.json: $(CONTACTS_DW) $(IMPULSE_DW) $(FOUT)/fig7/impulse-line-dw19.json $(REPORT)
	$(T0) $(LAUNCH) $(REPORT) means --x dw \
	    panel:"contacts, steel grains" series:grain–grain y:/grain_grain_mean err:/grain_grain_std $(CONTACTS_DW) \
	    series:grain–wall y:/grain_wall_mean err:/grain_wall_std $(CONTACTS_DW) \
	    panel:"impulse slope, steel grains" y:abs:/impulse_slope_right_mg_mm_per_us2 $(IMPULSE_DW) \
	    --title "Fig. 7(a), (b): contacts and wall impulse deep in quasi-equilibrium, steel grains" \
	    $(caption) \
	    -o $(FOUT)/fig7/fig7 $(T1)
$(FOUT)/fig7/fig7cd.json: $(CONTACTS_HOM) $(IMPULSE_HOM) $(REPORT)
	$(T0) $(LAUNCH) $(REPORT) means --x rho-d --letters cd \
	    panel:"contacts, homogeneous" series:grain–grain y:/grain_grain_mean err:/grain_grain_std $(CONTACTS_HOM) \
	    series:grain–wall y:/grain_wall_mean err:/grain_wall_std $(CONTACTS_HOM) \
	    panel:"impulse slope, homogeneous" y:abs:/impulse_slope_right_mg_mm_per_us2 $(IMPULSE_HOM) \
	    --title "Fig. 7(c), (d): contacts and wall impulse deep in quasi-equilibrium, homogeneous chains" \
	    $(caption) \
	    -o $(FOUT)/fig7/fig7cd $(T1)

$(FOUT)/fig8/fig8.json: $(IMPULSE_DW) $(IMPULSE_HOM) $(FOUT)/fig8/delta32-soft.json $(FOUT)/fig8/delta32-homogeneous.json $(REPORT)
	$(T0) $(LAUNCH) $(REPORT) scatter --y /delta32_right_mm3_2 \
	    series:"soft walls (steel grains)" $(IMPULSE_DW) series:homogeneous x:rho-d $(IMPULSE_HOM) \
	    fit:$(FOUT)/fig8/delta32-soft.json fit:$(FOUT)/fig8/delta32-homogeneous.json \
	    --title "Fig. 8: end-grain–wall overlap ⟨δ^{3/2}⟩ against ρD_w" \
	    $(caption) \
	    -o $(FOUT)/fig8/fig8 $(T1)

$(FOUT)/fig10/fig10.json: $(FOUT)/fig10/spectrum-n39.parquet $(FOUT)/fig10/spectrum-n40.parquet $(REPORT)
	$(T0) $(LAUNCH) $(REPORT) spectrum label:"grain 19, N = 39 (3 soft grains)" $(FOUT)/fig10/spectrum-n39.parquet \
	    label:"grain 21, N = 40 (4 soft grains)" $(FOUT)/fig10/spectrum-n40.parquet --x-range 0:8000 \
	    --title "Fig. 10: DCT of v² of a soft grain, the first 100 000 µs" \
	    $(caption) \
	    -o $(FOUT)/fig10/fig10 $(T1)

# Fig. 11: the scaling collapse of the homogeneous chains.
$(FOUT)/fig11/fig11.json: $(VMEAN_HOM) $(REPORT)
	$(T0) $(LAUNCH) $(REPORT) series --x-scale log --x-over-clock --y-over-kick --y-col vmax_mm_per_us_mean \
	    --x-label "t / (ρD/ρD_steel)^{2/5} (ms, steel clock)" --y-label "|v_max| / v0, mean over members" \
	    $(foreach m,$(HOM),label:$(m) $(FOUT)/fig3/mean/vmax-$(m).parquet) \
	    --title "Fig. 11: the scaling collapse, homogeneous chains, N = 38" \
	    $(caption) \
	    -o $(FOUT)/fig11/fig11 $(T1)

# Fig. 12: the initial solitary wave at the far wall (chain-analyze walls),
# from the early runs of Fig. 1 (sampled every 2 µs).
WALLS_DW := $(foreach d,$(FIG1_DW),$(FOUT)/fig12/walls-dw$(d).parquet)
$(FOUT)/fig12/walls-dw%.parquet: $(FOUT)/fig1/trajectory-dw%.parquet $(ANALYZE)
	$(T0) $(LAUNCH) $(ANALYZE) walls $< -o $@ $(T1)
$(FOUT)/fig12/fig12.json: $(WALLS_DW) $(REPORT)
	$(T0) $(LAUNCH) $(REPORT) means --x dw \
	    panel:"the ISW's first pulse on the far wall" ylabel:"time (µs)" series:"measured: width at half the peak overlap" y:/isw_half_width_us $(WALLS_DW) \
	    series:"two-body Hertz bounce: width at half maximum" y:/hertz_half_width_us $(WALLS_DW) \
	    series:"two-body Hertz contact time" y:/hertz_contact_time_us $(WALLS_DW) \
	    --title "Fig. 12: the initial solitary wave at the far wall against D_w" \
	    $(caption) \
	    -o $(FOUT)/fig12/fig12 $(T1)

# Fig. 13: ergodicity deep in QEQ (Thirumalai-Mountain metric on the kinetic
# energy from 20 ms on the steel clock), the members' mean with its spread.
$(FOUT)/fig13/mean/ergodicity-%.parquet: $(FOUT)/fig13/ergodicity-%.parquet $(ANALYZE)
	@mkdir -p $(@D)
	$(T0) $(LAUNCH) $(ANALYZE) ensemble $< -o $@ $(T1)
ERG_MEAN := $(foreach e,$(ERGODICITY),$(FOUT)/fig13/mean/ergodicity-$(e).parquet)
$(FOUT)/fig13/fig13.json: $(ERG_MEAN) $(ERGODICITY:%=$(FOUT)/fig13/ergodicity-%.parquet) $(REPORT)
	$(T0) $(LAUNCH) $(REPORT) series --y-col omega_ratio_mean --band-col omega_ratio_std \
	    --y-label "Ω(t₀)/Ω(t), mean over members" \
	    label:"steel grains, D_w = 19" $(FOUT)/fig13/mean/ergodicity-dw19.parquet \
	    label:"homogeneous steel" $(FOUT)/fig13/mean/ergodicity-stainless-steel.parquet \
	    --title "Fig. 13: ergodicity deep in QEQ, N = 38" \
	    $(caption) \
	    -o $(FOUT)/fig13/fig13 $(T1)

# ---------------------------------------------------------------- targets

fig1:  $(FOUT)/fig1/fig1.json
fig2:  $(FOUT)/fig2/fig2.json
fig3:  $(FOUT)/fig3/fig3.json
fig4:  $(FOUT)/fig4/fig4.json
fig5:  $(FOUT)/fig5/fig5a.json $(FOUT)/fig5/fig5bd.json $(FOUT)/fig5/fig5c.json $(FOUT)/fig5/energy-dw19.parquet
fig6:  $(FOUT)/fig6/fig6a.json $(FOUT)/fig6/fig6b.json $(FOUT)/fig6/fig6d.json
fig7:  $(FOUT)/fig7/fig7.json $(FOUT)/fig7/fig7cd.json
fig8:  $(FOUT)/fig8/fig8.json
fig9:  $(FOUT)/fig9/fig9.json
fig10: $(FOUT)/fig10/fig10.json
fig11: $(FOUT)/fig11/fig11.json
fig12: $(FOUT)/fig12/fig12.json
fig13: $(FOUT)/fig13/fig13.json
figures: $(FIGURES)

SIDECARS := $(FOUT)/fig1/fig1.json $(FOUT)/fig2/fig2.json $(FOUT)/fig3/fig3.json $(FOUT)/fig4/fig4.json \
            $(FOUT)/fig5/fig5a.json $(FOUT)/fig5/fig5bd.json $(FOUT)/fig5/fig5c.json \
            $(FOUT)/fig6/fig6a.json $(FOUT)/fig6/fig6b.json $(FOUT)/fig6/fig6d.json \
            $(FOUT)/fig7/fig7.json $(FOUT)/fig7/fig7cd.json $(FOUT)/fig8/fig8.json \
            $(FOUT)/fig9/fig9.json $(FOUT)/fig10/fig10.json $(FOUT)/fig11/fig11.json \
            $(FOUT)/fig12/fig12.json $(FOUT)/fig13/fig13.json
$(foreach f,$(SIDECARS),$(eval $(f): $(CAPTIONS)/$(basename $(notdir $(f))).txt))

$(FOUT)/report/index.html: $(SIDECARS) $(FIG5_FITS) data/paper-values.json $(REPORT)
	$(T0) $(LAUNCH) $(REPORT) page --figures $(FOUT) --values data/paper-values.json --fits $(FOUT) -o $@ \
	    --title "Granular chains with soft boundaries: the figures, reproduced$(if $(filter 1,$(QUICK)), (QUICK=1: short runs, small sweeps, $(MEMBERS) members))" \
	    --expect $(subst $(space),$(comma),$(strip $(STEMS))) $(T1)

report: $(FOUT)/report/index.html
	@echo "report: $<"

# `make all`: each figure in turn (every one with -j from the command line),
# timed; then the page; then the timing table (with the CPU time of every
# stage, from the shell's `times`, and the machine and kernel it ran on)
# and the slowest stages.
# Under a launcher (LAUNCH set: a cluster) in one graph instead, the page
# and everything it needs at once, so that no figure waits for the slowest
# stage of the one before while the allocation's CPUs idle (the files are
# the same). ALL_BY_FIGURE=1|0 chooses either way.
# (Under `make -n` only the figure targets are listed: the loop would run.)
ALL_BY_FIGURE ?= $(if $(strip $(LAUNCH)),0,1)
ALL_PASSES = $(if $(filter 1,$(ALL_BY_FIGURE)),$(FIGURES) report,report)
ifneq (,$(findstring n,$(firstword -$(MAKEFLAGS))))
all: $(FIGURES) report
else
all: $(BIN)/chain-sim $(ANALYZE) $(BIN)/chain-fit $(REPORT)
	@mkdir -p $(FOUT)/log; : > $(FOUT)/log/figures.txt; touch $(FOUT)/log/stages.txt; start=$$(date +%s.%N); \
	skip=$$(wc -l < $(FOUT)/log/stages.txt); \
	for f in $(ALL_PASSES); do \
	    t0=$$(date +%s.%N); \
	    $(MAKE) --no-print-directory $$f; \
	    awk -v a=$$t0 -v b=$$(date +%s.%N) -v f=$$f 'BEGIN { printf "  %-8s %8.1f s\n", f, b - a }' >> $(FOUT)/log/figures.txt; \
	done; \
	echo; echo "== time per figure (what it still needed; runs shared with an earlier figure count there)$(if $(filter 1,$(QUICK)), [QUICK=1])$(if $(filter 1,$(ALL_BY_FIGURE)),, [one graph: report = every figure and the page])"; \
	cat $(FOUT)/log/figures.txt; \
	awk -v a=$$start -v b=$$(date +%s.%N) 'BEGIN { printf "  %-8s %8.1f s\n", "total", b - a }'; \
	times > $(FOUT)/log/times.txt; \
	awk 'NR == 2 { gsub(/[ms]/, " "); printf "  %-8s %8.1f s of CPU (user + system, every stage)\n", "cpu", $$1 * 60 + $$2 + $$3 * 60 + $$4 }' $(FOUT)/log/times.txt; \
	echo "== where it ran: $$($(BIN)/chain-sim kernels | awk -F': ' 'NR <= 2 { printf "%s%s", (NR > 1 ? "; " : ""), $$2 }'); $$(nproc) CPUs; THREADS=$(THREADS) per run; KERNEL=$(KERNEL) (the fastest here: $$($(BIN)/chain-sim kernels | awk '$$1 == "lanes" { print $$4 }'))"; \
	tail -n +$$((skip + 1)) $(FOUT)/log/stages.txt > $(FOUT)/log/this-build.txt; \
	if [ -s $(FOUT)/log/this-build.txt ]; then \
	    echo "== slowest stages of this build (seconds; all: $(FOUT)/log/stages.txt)"; \
	    sort -rn $(FOUT)/log/this-build.txt | awk 'NR <= 10'; fi; \
	echo "report: $(FOUT)/report/index.html"
endif

quick:
	$(MAKE) --no-print-directory QUICK=1 all

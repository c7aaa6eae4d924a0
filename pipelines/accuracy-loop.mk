# pipelines/accuracy-loop.mk — what accuracy costs, measured on what the loop
# delivers at the production geometry (issue 16 item 8). The loop's law is the
# homogeneous laws phi(J), mu(J), Theta(J) fitted to the homogeneous runs
# (sf-fit --fit hom), used by sf-predict --closure-form homogeneous; every knob
# changes that law (re-fitted) or how the simulations are measured, and its
# error is that of the law's constants and of its predictions of the flows it
# was not fitted on, against the production simulations, beside the CPU time
# the knob costs:
#   realizations   the homogeneous runs of 1, 2, 3 or 4 seeds (re-binned)
#   window         their sampling window: strain 2-4, 2-7 or 2-12 (re-binned)
#   integrator     the homogeneous sweep re-run with a 4x shorter step
#                  (disp_max 0.01, dt_max 0.1: SPEC's advice near jamming)
#   pump           the sweep re-run with the pump coupling off
#   box            the sweep re-run in 12^3 and 10^3 boxes (20^3 in production)
#   blocks         the predictions compared against the simulations binned
#                  other ways (centre/volume assignment, width 1, 2, 4 a,
#                  a Lucy kernel of width 4 a): how the measurement moves the error
#   fit            the phi(J) error floor (0, 0.001, 0.002, 0.005)
# It needs the production runs: make -f pipelines/paper.mk SIZE=production OUT=...
#   make -f pipelines/accuracy-loop.mk SIZE=production OUT=/path/to/production -j2
# Output: $(LOOP)/accuracy-loop.tsv (one row per variant), $(LOOP)/pareto.png.
SIZE ?= production
include $(dir $(lastword $(MAKEFILE_LIST)))common.mk

LOOP ?= $(OUT)/loop
# the flows predicted: the validation forcings and the Kolmogorov sin runs at Ly 100a
LOOP_CASES ?= $(foreach p,$(VAL_PHI_LIST),val/L$(VAL_LY)-phi$(p)) $(foreach p,$(HARM_PHI_LIST),val/harm-L$(HARM_LY)-phi$(p)) \
              $(foreach p,$(KOL_PHI_LIST),kol/L100-phi$(p))
# how the production profiles are measured (the reference) and the alternatives
LOOP_REF_BIN ?= --assign volume -w 4
LOOP_BINNINGS ?= centre-w1 centre-w4 volume-w1 volume-w2 volume-w4 kernel-w1-k4
binflags = $(if $(filter centre-w1,$(1)),--assign centre -w 1,$(if $(filter centre-w4,$(1)),--assign centre -w 4, \
	$(if $(filter volume-w1,$(1)),--assign volume -w 1,$(if $(filter volume-w2,$(1)),--assign volume -w 2, \
	$(if $(filter volume-w4,$(1)),--assign volume -w 4,--assign kernel -w 1 --kernel-width 4)))))
LOOP_SKIP ?= $(KOL_SKIP_STRAIN)
HOM_SKIP  ?= $(HOM_SKIP_STRAIN)
FIT       ?= $(SF_FIT) $(QUIET) --fit hom
PREDICT   ?= $(SF_PREDICT) $(QUIET) --closure-form homogeneous

# ---- the homogeneous tables of each law variant -----------------------------
# re-binned from the production runs: base (4 seeds, strain 2-12), real1-3, window4/7
LOOP_REBIN := base real1 real2 real3 window4 window7
rebin_seeds = $(if $(filter real1,$(1)),1,$(if $(filter real2,$(1)),1 2,$(if $(filter real3,$(1)),1 2 3,$(SEEDS))))
rebin_until = $(if $(filter window4,$(1)),--until-strain 4,$(if $(filter window7,$(1)),--until-strain 7))
define rebin_template
$(LOOP)/hom/$(1)/phi$(2).tsv: $(foreach s,$(call rebin_seeds,$(1)),$(OUT)/hom/phi$(2)/r$(s).sf)
	@mkdir -p $$(@D)
	@$(NICE) $(SF_BIN) -q -n 1 --skip-strain $(HOM_SKIP) $(call rebin_until,$(1)) -o $$@ $$^
endef
$(foreach v,$(LOOP_REBIN),$(foreach p,$(HOM_PHI_LIST),$(eval $(call rebin_template,$(v),$(p)))))
# re-run: the homogeneous sweep with one knob changed (2 seeds: their CPU is
# compared per seed with the production's)
LOOP_RERUN := fine pumpoff box12 box10
rerun_knobs = $(if $(filter fine,$(1)),DISP_MAX=0.01 OD_DT_MAX=0.1,$(if $(filter pumpoff,$(1)),PUMP=off, \
	$(if $(filter box12,$(1)),HOM_BOX=12$(comma)12$(comma)12,HOM_BOX=10$(comma)10$(comma)10)))
LOOP_RERUN_SEEDS ?= 2
# the build the re-runs simulate with: the production's own, so that only the
# knob differs (LOOP_RUN_BIN=/path/to/production/bin/)
LOOP_RUN_BIN ?= $(BIN)
define rerun_template
$(LOOP)/runs/$(1)/done:
	@mkdir -p $$(@D)
	@echo "loop    the homogeneous sweep, $(1): $(call rerun_knobs,$(1))"
	@$(MAKE) --no-print-directory -f $(PIPE)/homogeneous.mk SIZE=$(SIZE) OUT=$(LOOP)/runs/$(1) BIN=$(LOOP_RUN_BIN) \
	  NICE='$(NICE)' QUIET=$(QUIET) REALIZATIONS=$(LOOP_RERUN_SEEDS) $(call rerun_knobs,$(1)) homogeneous
	@touch $$@
$(foreach p,$(HOM_PHI_LIST),$(LOOP)/hom/$(1)/phi$(p).tsv): $(LOOP)/runs/$(1)/done
	@mkdir -p $$(@D)
	@cp $(LOOP)/runs/$(1)/hom/$$(notdir $$@) $$@
endef
$(foreach v,$(LOOP_RERUN),$(eval $(call rerun_template,$(v))))

# ---- the laws ----------------------------------------------------------------
LOOP_FLOORS := floor0 floor0.001 floor0.005
LOOP_LAWS := $(LOOP_REBIN) $(LOOP_RERUN) $(LOOP_FLOORS)
law_tables = $(foreach p,$(HOM_PHI_LIST),$(LOOP)/hom/$(if $(filter floor%,$(1)),base,$(1))/phi$(p).tsv)
law_flags = $(if $(filter floor%,$(1)),--phi-floor $(patsubst floor%,%,$(1)))
define law_template
$(LOOP)/law/$(1).law: $(call law_tables,$(1))
	@mkdir -p $$(@D)
	@echo "loop    law $$@"
	@$(NICE) $(FIT) $(call law_flags,$(1)) -o $$@ $$^
endef
$(foreach v,$(LOOP_LAWS),$(eval $(call law_template,$(v))))

# ---- the measured profiles -----------------------------------------------------
define prof_template
$(LOOP)/prof/$(1)/$(2).tsv: $(foreach s,$(SEEDS),$(OUT)/$(2)/r$(s).sf)
	@mkdir -p $$(@D)
	@$(NICE) $(SF_BIN) -q --skip-strain $(LOOP_SKIP) $(call binflags,$(1)) -o $$@ $$^
endef
$(foreach b,$(LOOP_BINNINGS),$(foreach c,$(LOOP_CASES),$(eval $(call prof_template,$(b),$(c)))))

# ---- the predictions: every law against the reference profiles, the base
# law against every binning
LOOP_REF_BINNING ?= volume-w4
define pred_template
$(LOOP)/pred/$(1)/$(3).tsv: $(LOOP)/law/$(2).law $(LOOP)/prof/$(4)/$(3).tsv
	@mkdir -p $$(@D)
	@$(NICE) $(PREDICT) --least-squares --law $$< --compare $(LOOP)/prof/$(4)/$(3).tsv -o $$@
endef
$(foreach v,$(LOOP_LAWS),$(foreach c,$(LOOP_CASES),$(eval $(call pred_template,law-$(v),$(v),$(c),$(LOOP_REF_BINNING)))))
$(foreach b,$(LOOP_BINNINGS),$(foreach c,$(LOOP_CASES),$(eval $(call pred_template,bin-$(b),base,$(c),$(b)))))
LOOP_VARIANTS := $(foreach v,$(LOOP_LAWS),law-$(v)) $(foreach b,$(LOOP_BINNINGS),bin-$(b))
LOOP_PREDS := $(foreach v,$(LOOP_VARIANTS),$(foreach c,$(LOOP_CASES),$(LOOP)/pred/$(v)/$(c).tsv))

# ---- the table and the plot ----------------------------------------------------
$(LOOP)/accuracy-loop.tsv: $(LOOP_PREDS) $(PIPE)/accuracy-loop.sh
	@echo "loop    $@"
	@sh $(PIPE)/accuracy-loop.sh $(LOOP) '$(OUT)' '$(LOOP_VARIANTS)' '$(LOOP_CASES)' '$(SEEDS)' '$(HOM_PHI_LIST)' \
	  '$(HOM_STRAIN)' '$(HOM_SKIP)' > $@.tmp && mv $@.tmp $@
$(LOOP)/pareto.png: $(LOOP)/accuracy-loop.tsv $(PIPE)/plots/pareto-loop.gp $(PIPE)/plots/common.gp
	@echo "figure  $@"
	@$(GNUPLOT) -e "file='$<'; out='$@.tmp'" $(PIPE)/plots/pareto-loop.gp && mv $@.tmp $@

.PHONY: accuracy-loop
accuracy-loop: $(LOOP)/accuracy-loop.tsv $(LOOP)/pareto.png
.DEFAULT_GOAL := accuracy-loop

# pipelines/accuracy.mk — what accuracy costs in time (`make accuracy`).
# One knob at a time around a base setting, each run at reduced size:
#   shear (Lees-Edwards) at phi = ACC_PHI: error of mu, J, Theta (box averages);
#   Kolmogorov sin at mean phi ACC_KPHI, Ly = ACC_LY: error of phi(y) and of P;
# against the most accurate value of the same knob (its reference), with the
# wall and CPU time every run cost. Knobs: integrator, dt/tau_lub, St, contact
# stiffness k, h_c, system size (runs); frames, realizations, bin width
# (re-binning the base runs, no extra simulation).
#   make -f pipelines/accuracy.mk [OUT=out] [SIZE=small|paper] -j2
# Output: $(OUT)/accuracy/accuracy.tsv, $(OUT)/accuracy/pareto.png;
# every variant in $(OUT)/accuracy/{shear,kol}/KNOB-VALUE/ (a full pipeline OUT).
# Written up in pipelines/ACCURACY.md.
include $(dir $(lastword $(MAKEFILE_LIST)))common.mk

ACC ?= $(OUT)/accuracy
# not $(MAKE): a dry run (make -n) must not start the variant pipelines
SUBMAKE = $(MAKE) -j1
ifeq ($(SIZE),paper)
ACC_BOX      ?= 20
ACC_STRAIN   ?= 10
ACC_SKIP     ?= 2
ACC_KLX      ?= 20
ACC_LY       ?= 100
ACC_KSTRAIN  ?= 40
ACC_KSKIP    ?= 20
ACC_REAL     ?= 6
ACC_SAMPLE   ?= 0.04
ACC_ST       ?= 0.01
ACC_DT_LIST  ?= 0.05 0.1 0.5 1.0 1.5
ACC_ST_LIST  ?= 0.001 0.003 0.03 0.1
ACC_K_LIST   ?= 1e3 3e3 3e4 1e5 1e6
ACC_HC_LIST  ?= 0.0005 0.002 0.005
ACC_BOX_LIST ?= 10 14 28
ACC_OD_LIST  ?= 0.005 0.002 0.001 0.0005
else
ACC_BOX      ?= 8
ACC_STRAIN   ?= 0.6
ACC_SKIP     ?= 0.2
ACC_KLX      ?= 7
ACC_LY       ?= 16
ACC_KSTRAIN  ?= 1
ACC_KSKIP    ?= 0.5
ACC_REAL     ?= 2
ACC_SAMPLE   ?= 0.01
ACC_ST       ?= 0.1
ACC_DT_LIST  ?= 0.05 0.1 0.5 1.0
ACC_ST_LIST  ?= 0.025 0.05 0.2
ACC_K_LIST   ?= 3e3 3e4 1e5
ACC_HC_LIST  ?= 0.0005 0.002 0.005
ACC_BOX_LIST ?= 7 10
ACC_OD_LIST  ?= 0.002
endif
ACC_PHI      ?= 0.58
ACC_KPHI     ?= 0.58
ACC_DT       ?= 0.2
ACC_K        ?= 1e4
ACC_HC       ?= 0.001
# post-processing knobs, applied to the base runs
ACC_FRAMES_LIST ?= 0.25 0.5
ACC_WIDTH_LIST  ?= 0.5 2
ACC_SEEDS := $(shell seq 1 $(ACC_REAL))

# knob -> make assignments for the sub-pipeline
acc_set_dt  = DT_OVER_TAU=$(1)
acc_set_st  = ST=$(1)
acc_set_k   = STIFFNESS=$(1)
acc_set_hc  = H_C=$(1)
acc_set_box = HOM_BOX=$(1),$(1),$(1) LX=$(1)
# the overdamped integrator (euler, as in ACCURACY.md: the heun default's step study
# is tests/bench/RESULTS-overdamped.md) at its default tolerance/preconditioner, disp_max varied
acc_set_od  = INTEGRATOR=overdamped OD_METHOD=euler DISP_MAX=$(1)
ACC_VARIANTS := base $(foreach v,$(ACC_DT_LIST),dt-$(v)) $(foreach v,$(ACC_ST_LIST),st-$(v)) \
  $(foreach v,$(ACC_K_LIST),k-$(v)) $(foreach v,$(ACC_HC_LIST),hc-$(v)) \
  $(foreach v,$(ACC_BOX_LIST),box-$(v)) $(foreach v,$(ACC_OD_LIST),od-$(v))
# the Kolmogorov runs cost ~10x the shear runs: a subset of the variants
ACC_KOL_VARIANTS ?= $(filter-out dt-0.05 st-0.025 k-3e4 hc-0.005 box-%,$(ACC_VARIANTS))
acc_knob  = $(word 1,$(subst -, ,$(1)))
acc_value = $(word 2,$(subst -, ,$(1)))
acc_assign = $(if $(filter base,$(1)),,$(call acc_set_$(call acc_knob,$(1)),$(call acc_value,$(1))))

ACC_COMMON = SIZE=small QUIET=-q REALIZATIONS=$(ACC_REAL) SAMPLE_STRAIN=$(ACC_SAMPLE) \
  ST=$(ACC_ST) DT_OVER_TAU=$(ACC_DT) STIFFNESS=$(ACC_K) H_C=$(ACC_HC) INTEGRATOR=verlet
ACC_SHEAR = $(ACC_COMMON) HOM_PHI_LIST=$(ACC_PHI) HOM_BOX=$(ACC_BOX),$(ACC_BOX),$(ACC_BOX) \
  HOM_STRAIN=$(ACC_STRAIN) HOM_SKIP_STRAIN=$(ACC_SKIP)
ACC_KOL = $(ACC_COMMON) KOL_PHI_LIST=$(ACC_KPHI) KOL_LY_LIST=$(ACC_LY) LX=$(ACC_KLX) \
  KOL_STRAIN=$(ACC_KSTRAIN) KOL_SKIP_STRAIN=$(ACC_KSKIP)

# status: "ok" or "failed: <last line of the log>" (a variant that cannot run,
# e.g. an integrator missing from this build, is a row, not a stop)
# acc_run_template FLOW(shear|kol) VARIANT
define acc_run_template
$(ACC)/$(1)/$(2)/status:
	@mkdir -p $$(@D)
	@echo "accuracy $(1) $(2)"
	@if $(SUBMAKE) --no-print-directory -f $(PIPE)/$(if $(filter shear,$(1)),homogeneous,kolmogorov).mk \
	    OUT=$(ACC)/$(1)/$(2) $(if $(filter shear,$(1)),$(ACC_SHEAR),$(ACC_KOL)) $(call acc_assign,$(2)) \
	    > $$(@D)/log.txt 2>&1; then echo ok > $$@.tmp; \
	  else echo "failed: $$$$(grep -i error $$(@D)/log.txt | head -1)" > $$@.tmp; fi
	@mv $$@.tmp $$@
endef
$(foreach v,$(ACC_VARIANTS),$(eval $(call acc_run_template,shear,$(v))))
$(foreach v,$(ACC_KOL_VARIANTS),$(eval $(call acc_run_template,kol,$(v))))

# box averages of the shear runs: one block over the whole box
$(ACC)/shear/%/summary.tsv: $(ACC)/shear/%/status
	@if grep -q '^ok' $<; then $(NICE) $(SF_BIN) -q -n 1 --skip-strain $(ACC_SKIP) -o $@ $(ACC)/shear/$*/hom/phi$(ACC_PHI)/r*.sf; \
	 else cp $< $@; fi

# post-processing variants of the base runs
ACC_BASE_SHEAR = $(foreach s,$(ACC_SEEDS),$(ACC)/shear/base/hom/phi$(ACC_PHI)/r$(s).sf)
ACC_BASE_KOL   = $(foreach s,$(ACC_SEEDS),$(ACC)/kol/base/kol/L$(ACC_LY)-phi$(ACC_KPHI)/r$(s).sf)
acc_skip = $(shell awk 'BEGIN{print $(2) - $(1)*($(2) - $(3))}')
define acc_post_template
$(ACC)/post/frames-$(1)/shear.tsv: $(ACC)/shear/base/status
	@mkdir -p $$(@D)
	@$(SF_BIN) -q -n 1 --skip-strain $(call acc_skip,$(1),$(ACC_STRAIN),$(ACC_SKIP)) -o $$@ $(ACC_BASE_SHEAR)
$(ACC)/post/frames-$(1)/kol.tsv: $(ACC)/kol/base/status
	@mkdir -p $$(@D)
	@$(SF_BIN) -q --skip-strain $(call acc_skip,$(1),$(ACC_KSTRAIN),$(ACC_KSKIP)) -o $$@ $(ACC_BASE_KOL)
endef
$(foreach f,$(ACC_FRAMES_LIST),$(eval $(call acc_post_template,$(f))))
define acc_real_template
$(ACC)/post/real-$(1)/shear.tsv: $(ACC)/shear/base/status
	@mkdir -p $$(@D)
	@$(SF_BIN) -q -n 1 --skip-strain $(ACC_SKIP) -o $$@ $(wordlist 1,$(1),$(ACC_BASE_SHEAR))
$(ACC)/post/real-$(1)/kol.tsv: $(ACC)/kol/base/status
	@mkdir -p $$(@D)
	@$(SF_BIN) -q --skip-strain $(ACC_KSKIP) -o $$@ $(wordlist 1,$(1),$(ACC_BASE_KOL))
endef
ACC_REAL_SUB := $(filter-out $(ACC_REAL),$(ACC_SEEDS))
$(foreach n,$(ACC_REAL_SUB),$(eval $(call acc_real_template,$(n))))
$(ACC)/post/width-%/kol.tsv: $(ACC)/kol/base/status
	@mkdir -p $(@D)
	@$(SF_BIN) -q -w $* --skip-strain $(ACC_KSKIP) -o $@ $(ACC_BASE_KOL)

ACC_SUMMARIES := $(foreach v,$(ACC_VARIANTS),$(ACC)/shear/$(v)/summary.tsv) $(foreach v,$(ACC_KOL_VARIANTS),$(ACC)/kol/$(v)/status)
ACC_POST := $(foreach f,$(ACC_FRAMES_LIST),$(ACC)/post/frames-$(f)/shear.tsv $(ACC)/post/frames-$(f)/kol.tsv) \
  $(foreach n,$(ACC_REAL_SUB),$(ACC)/post/real-$(n)/shear.tsv $(ACC)/post/real-$(n)/kol.tsv) \
  $(foreach w,$(ACC_WIDTH_LIST),$(ACC)/post/width-$(w)/kol.tsv)

$(ACC)/accuracy.tsv: $(ACC_SUMMARIES) $(ACC_POST) $(PIPE)/accuracy.py
	@echo "accuracy $@"
	@python3 $(PIPE)/accuracy.py --dir $(ACC) --phi $(ACC_PHI) --kphi $(ACC_KPHI) --ly $(ACC_LY) \
	  --base dt=$(ACC_DT),st=$(ACC_ST),k=$(ACC_K),hc=$(ACC_HC),box=$(ACC_BOX),real=$(ACC_REAL),frames=1,width=$(BLOCK_WIDTH) \
	  --strain $(ACC_STRAIN),$(ACC_SKIP) --kstrain $(ACC_KSTRAIN),$(ACC_KSKIP) -o $@.tmp
	@mv $@.tmp $@

$(ACC)/pareto.png: $(ACC)/accuracy.tsv $(PIPE)/plots/pareto.gp $(PIPE)/plots/common.gp
	@cd $(PIPE)/plots && $(GNUPLOT) -e "file='$(abspath $<)'; out='$(abspath $@).tmp'" pareto.gp
	@mv $@.tmp $@
	@echo "accuracy table: $(abspath $<)"; echo "Pareto plot:    $(abspath $@)"

.PHONY: accuracy
accuracy: $(ACC)/accuracy.tsv $(ACC)/pareto.png
.DEFAULT_GOAL := accuracy

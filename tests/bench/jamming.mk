# Near jamming (issue 15 item 2): is the overdamped integrator's default within
# 2% of a converged reference in mu and P at phi = 0.63-0.64, judged by
# independent runs long enough to decorrelate (not paired short windows, whose
# trajectories stay correlated and hide a bias the statistics would show)?
#
# For each phi and realization r (sf-init seed r, simple shear at St = ST,
# the full model with k = 1e4 as tests/bench/overdamped.sh), a pre-shear of
# PRE strain with the default settings, then from it STRAIN strain with the
# default and, separately, STRAIN with the reference settings. The first SKIP
# strain of each run is dropped (the runs separate from their common start
# within about one strain), then each run gives one mean of sigma_xy and P;
# the table compares the two settings' means over the R realizations, with
# the standard error from the spread between realizations, and gives the
# CPU of each. The reference's own convergence: REF2 (half its disp_max)
# paired against it over a short window from the first pre-shear.
#
#   make -f tests/bench/jamming.mk [N=500] [PHIS="0.63 0.64"] [R=4] [STRAIN=12] -j2
# Resumes (make): every run is a file in OUT; results in
# tests/bench/RESULTS-jamming.md with the command and the machine's load.
top := $(abspath $(dir $(lastword $(MAKEFILE_LIST)))/../..)
BIN ?= $(top)/bin
OUT ?= $(top)/build/bench-jamming
N ?= 500
PHIS ?= 0.63 0.64
R ?= 4
ST ?= 0.01
PRE ?= 2
STRAIN ?= 12
SKIP ?= 1
EVERY ?= 0.05
NICE ?= nice -n 10
REF ?= method heun|disp_max 0.005|tolerance 1e-5|dt_max 0.1|max_iterations 20000
REF2 ?= method heun|disp_max 0.0025|tolerance 1e-5|dt_max 0.1|max_iterations 20000
REF2_STRAIN ?= 0.3
RESULT ?= $(top)/tests/bench/RESULTS-jamming.md
TIME = /usr/bin/time -f '%U %S' -o $@.time
export OMP_NUM_THREADS = 1

reals := $(shell seq 1 $(R))
runs := $(foreach p,$(PHIS),$(foreach r,$(reals),$(OUT)/phi$(p)/r$(r)/default.sf $(OUT)/phi$(p)/r$(r)/reference.sf))
checks := $(foreach p,$(PHIS),$(OUT)/phi$(p)/r1/ref2.sf)

all: $(RESULT)
runs: $(runs) $(checks)

# scene lines: the flow, the integrator's lines (| separated), the effects
define scene
printf 'flow shear\n  shear_rate $(ST)\nintegrator overdamped\n' > $@.tmp
$(if $(1),printf '  %s\n' $(foreach l,$(subst |, ,$(subst $(space),~,$(1))),"$(subst ~, ,$(l))") >> $@.tmp)
printf 'effect contact\n  stiffness 1e4\neffect lubrication\neffect lubrication_tangential\neffect drag\n' >> $@.tmp
mv $@.tmp $@
endef
space := $(subst ,, )

$(OUT)/default.scene:
	@mkdir -p $(@D)
	$(call scene,)
$(OUT)/reference.scene:
	@mkdir -p $(@D)
	$(call scene,$(REF))
$(OUT)/ref2.scene:
	@mkdir -p $(@D)
	$(call scene,$(REF2))

# realization r: its own packing (seed r) and pre-shear
$(OUT)/phi%/pre.sf: $(OUT)/default.scene
	@mkdir -p $(@D)
	$(NICE) $(BIN)/sf-init -q -n $(N) -p $(*D) -s $(patsubst r%,%,$(*F)) --shear-rate $(ST) -o $(@D)/init.sf
	$(NICE) $(BIN)/sf-run -q -j 1 --strain $(PRE) $(OUT)/default.scene -i $(@D)/init.sf -o $@
$(OUT)/phi%/default.sf: $(OUT)/phi%/pre.sf $(OUT)/default.scene
	$(TIME) $(NICE) $(BIN)/sf-run -q -j 1 --strain $(STRAIN) --every-strain $(EVERY) $(OUT)/default.scene -i $< -o $@
$(OUT)/phi%/reference.sf: $(OUT)/phi%/pre.sf $(OUT)/reference.scene
	$(TIME) $(NICE) $(BIN)/sf-run -q -j 1 --strain $(STRAIN) --every-strain $(EVERY) $(OUT)/reference.scene -i $< -o $@
# the reference's convergence, paired over a short window from realization 1
$(OUT)/phi%/ref1.sf: $(OUT)/phi%/pre.sf $(OUT)/reference.scene
	$(TIME) $(NICE) $(BIN)/sf-run -q -j 1 --strain $(REF2_STRAIN) --every-strain 0.005 $(OUT)/reference.scene -i $< -o $@
$(OUT)/phi%/ref2.sf: $(OUT)/phi%/pre.sf $(OUT)/ref2.scene $(OUT)/phi%/ref1.sf
	$(TIME) $(NICE) $(BIN)/sf-run -q -j 1 --strain $(REF2_STRAIN) --every-strain 0.005 $(OUT)/ref2.scene -i $< -o $@

.PRECIOUS: $(OUT)/phi%/pre.sf $(OUT)/phi%/ref1.sf
$(RESULT): $(runs) $(checks) $(top)/tests/bench/jamming.py
	/usr/bin/python3 $(top)/tests/bench/jamming.py --out $(OUT) --phis "$(PHIS)" --R $(R) --skip $(SKIP) --every $(EVERY) --strain $(STRAIN) \
	    --cmd "make -f tests/bench/jamming.mk N=$(N) PHIS=\"$(PHIS)\" R=$(R) ST=$(ST) PRE=$(PRE) STRAIN=$(STRAIN) SKIP=$(SKIP)" \
	    --settings "default: the integrator's defaults; reference: $(REF); ref2: $(REF2)" > $@.tmp
	mv $@.tmp $@
.PHONY: all runs

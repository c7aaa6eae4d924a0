# pipelines/common.mk — variables and rules shared by every sf pipeline.
#
# Every knob is a make variable; set any of them on the command line:
#   make -f pipelines/paper.mk SIZE=paper OUT=/scratch/sf -j8
#   make -f pipelines/homogeneous.mk HOM_PHI_LIST="0.55 0.60" REALIZATIONS=4
# SIZE picks a preset (tiny | demo | small | paper); anything given explicitly
# overrides the preset. Output goes to $(OUT) (default out/, git-ignored).
# Every target is written to a temporary file and renamed, so an interrupted
# make resumes where it stopped; independent runs parallelise under make -j.
ifndef SF_COMMON_MK
SF_COMMON_MK := 1

SHELL       := /bin/bash
.SHELLFLAGS := -o pipefail -c
.DELETE_ON_ERROR:
.SUFFIXES:

SF_TOP ?= $(abspath $(dir $(lastword $(MAKEFILE_LIST)))..)
PIPE   := $(SF_TOP)/pipelines
# Tools: the source tree's bin/, or for an installed tree (SF_TOP =
# PREFIX/share/sf) PREFIX/bin; BIN= (empty) takes them from PATH.
BIN    ?= $(firstword $(foreach d,$(SF_TOP)/bin $(SF_TOP)/../../bin,$(if $(wildcard $(d)/sf-run),$(abspath $(d))/)))
SF_INIT    = $(BIN)sf-init
SF_RUN     = $(BIN)sf-run
SF_FLUCT   = $(BIN)sf-fluct
SF_BIN     = $(BIN)sf-bin
SF_FIT     = $(BIN)sf-fit
SF_PREDICT = $(BIN)sf-predict
GNUPLOT   ?= gnuplot
NICE      ?= nice
# Wall and CPU time of every sf-run, written next to its trajectory (.time:
# "wall user sys" seconds; with LAUNCH=slurm the wall time of srun, queueing
# included, and the CPU times of srun itself, not of the run).
TIME      ?= /usr/bin/time
OUT       ?= out
SIZE      ?= small
# -q quiet tools; QUIET= shows each tool's progress (on a terminal one line
# redrawn in place; into a log a line every SF_PROGRESS seconds, man sf.7).
QUIET     ?= -q

# Where the simulations run: LAUNCH=local (default: here, in parallel with
# make -j) or LAUNCH=slurm (each sf-init and sf-run through srun, so make -j N
# keeps N runs on the cluster at once; SLURM_FLAGS are added to srun, e.g.
# SLURM_FLAGS='-p short -t 2:00:00'). OUT must then be on a file system the
# nodes share. pipelines/slurm.mk submits all runs as one job array instead.
LAUNCH      ?= local
SLURM_FLAGS ?=
ifeq ($(LAUNCH),slurm)
RUN_LAUNCH  = srun --job-name=sf --ntasks=1 --cpus-per-task=$(THREADS) --quiet $(SLURM_FLAGS)
else ifneq ($(LAUNCH),local)
$(error LAUNCH must be local or slurm, not '$(LAUNCH)')
endif

# ---- presets -------------------------------------------------------------
# St = shear rate (rho = eta = a = 1): every run's max |du_inf/dy| is ST.
# Strains are in units of that rate; SAMPLE_STRAIN is the strain between frames.
ifeq ($(SIZE),tiny)            # seconds: the regression test of the whole chain
ST              ?= 0.1
HOM_PHI_LIST    ?= 0.58
HOM_BOX         ?= 7,7,7
HOM_STRAIN      ?= 0.1
HOM_SKIP_STRAIN ?= 0.02
KOL_PHI_LIST    ?= 0.55
KOL_LY_LIST     ?= 14
KOL_STRAIN      ?= 0.15
KOL_SKIP_STRAIN ?= 0.03
VAL_PHI_LIST    ?= 0.55
VAL_LY          ?= 14
LX              ?= 7
SAMPLE_STRAIN   ?= 0.01
REALIZATIONS    ?= 2
BANDS           ?= 10
FIG1_LY         ?= 14
FIG1_PHI        ?= 0.55
else ifeq ($(SIZE),demo)       # make demo: the loop closed in about a minute on 2 cores
# the production study's sin^3 case (20 x 100 x 20 a, mean phi 0.57, the
# overdamped integrator), two realizations started from its steady states
# (pipelines/states) and sampled for 3 strain, predicted from the forcing
# alone with the law committed from the production study (not fitted here)
INTEGRATOR      ?= overdamped
ST              ?= 0.01
HOM_PHI_LIST    ?=
KOL_PHI_LIST    ?=
KOL_LY_LIST     ?=
KOL_STRAIN      ?= 3.25
KOL_SKIP_STRAIN ?= 0.25
VAL_PHI_LIST    ?= 0.57
VAL_LY          ?= 100
LX              ?= 20
SAMPLE_STRAIN   ?= 0.04
EQ_SAMPLE_STRAIN ?= 0.25
REALIZATIONS    ?= 2
BANDS           ?= 50
BLOCK_WIDTH     ?= 4
BLOCK_ASSIGN    ?= volume
INIT_DIR        ?= $(PIPE)/states
FIT_LAW         ?= $(PIPE)/results/production/law.txt
FIT_LAW_SOURCE  ?= the production study of sf (pipelines/results/production: fitted to its homogeneous runs; not in this run)
PREDICT_FLAGS   ?= --closure-form homogeneous
BAND_LEVEL      ?= 0.9
MODEL_ERROR     ?= calibrated
FIG1_TABLE      ?= $(OUT)/val/L100-phi0.57.tsv
FIGURES         ?= $(OUT)/figures/fig1.png $(OUT)/figures/fig3.png
SLICE_RUN       ?= $(OUT)/val/L100-phi0.57/r1.sf
else ifeq ($(SIZE),small)      # minutes on 2 cores with the overdamped integrator (make -j2)
INTEGRATOR      ?= overdamped
ST              ?= 0.05
HOM_PHI_LIST    ?= 0.48 0.52 0.55 0.58 0.60 0.62 0.63
HOM_BOX         ?= 12,12,12
HOM_STRAIN      ?= 4
HOM_SKIP_STRAIN ?= 1
KOL_PHI_LIST    ?= 0.50 0.55 0.60
KOL_LY_LIST     ?= 25 50
KOL_STRAIN      ?= 10
KOL_SKIP_STRAIN ?= 5
VAL_PHI_LIST    ?= 0.55 0.57
VAL_LY          ?= 50
LX              ?= 10
SAMPLE_STRAIN   ?= 0.02
REALIZATIONS    ?= 2
BANDS           ?= 200
FIG1_LY         ?= 50
FIG1_PHI        ?= 0.60
else ifeq ($(SIZE),paper)      # the paper's boxes and sample counts (weeks of CPU)
ST              ?= 0.01
# up to 0.64: sf-init cannot pack phi 0.65 in a 20^3 a box ("packing is jammed",
# seeds 1 and 2; tests/bench/RESULTS-preset-cost.md), so a 0.65 case never starts
HOM_PHI_LIST    ?= 0.48 0.50 0.52 0.55 0.58 0.60 0.61 0.62 0.63 0.64
HOM_BOX         ?= 20,20,20
HOM_STRAIN      ?= 20
HOM_SKIP_STRAIN ?= 5
KOL_PHI_LIST    ?= 0.50 0.55 0.58 0.60 0.63
KOL_LY_LIST     ?= 50 100 200
KOL_STRAIN      ?= 40
KOL_SKIP_STRAIN ?= 20
VAL_PHI_LIST    ?= 0.55 0.57
VAL_LY          ?= 100
LX              ?= 20
SAMPLE_STRAIN   ?= 0.04
REALIZATIONS    ?= 6
BANDS           ?= 500
FIG1_LY         ?= 100
FIG1_PHI        ?= 0.60
GZIP            ?= -z
FIT_FALLBACK    ?= none
else ifeq ($(SIZE),production)  # the paper's geometry, overdamped: the loop closed on this machine (hours)
INTEGRATOR      ?= overdamped
ST              ?= 0.01
HOM_PHI_LIST    ?= 0.48 0.50 0.52 0.55 0.58 0.60 0.61 0.62 0.63 0.64
HOM_BOX         ?= 20,20,20
HOM_STRAIN      ?= 12
HOM_SKIP_STRAIN ?= 2
KOL_PHI_LIST    ?= 0.50 0.55 0.58 0.60 0.62
KOL_LY_LIST     ?= 50 100 200
KOL_STRAIN      ?= 40
KOL_SKIP_STRAIN ?= 20
VAL_PHI_LIST    ?= 0.55 0.57
VAL_LY          ?= 100
HARM_PHI_LIST   ?= 0.55 0.57
HARM_LY         ?= 100
LX              ?= 20
SAMPLE_STRAIN   ?= 0.04
EQ_SAMPLE_STRAIN ?= 1
REALIZATIONS    ?= 4
# 4 a volume blocks (5 a at Ly 50 a): width-a blocks alias the layering near
# the low-shear planes (block phi 0.45/0.8); see pipelines/README.md
BLOCK_WIDTH     ?= 4
BLOCK_ASSIGN    ?= volume
BANDS           ?= 200
FIG1_LY         ?= 100
FIG1_PHI        ?= 0.60
FIT_FLAGS       ?= -b 200 --sigma bootstrap
FIT_FALLBACK    ?= none
# the homogeneous laws predict (measured on the sin^3 phi 0.57 case: rms phi
# 0.0045, mu 4.6%; relations (1)-(3) fitted with the Kolmogorov runs: 0.007-0.009, 17-39%)
PREDICT_FLAGS   ?= --closure-form homogeneous
# bands that should hold the simulation in 90% of blocks: 90% intervals with
# the law's discrepancy on the (sin) Kolmogorov flows, which are not fitted
BAND_LEVEL      ?= 0.9
MODEL_ERROR     ?= calibrated
else
$(error SIZE must be tiny, demo, small, paper or production, not '$(SIZE)')
endif

# ---- physics and numerics (sf-model(7); defaults = pipelines/ACCURACY.md) ----
INTEGRATOR   ?= verlet
DT_OVER_TAU  ?= 0.2
# overdamped knobs; empty = the integrator's defaults (sf-effects(7): heun,
# disp_max 0.08, dt_max 0.85 of the stability limit, tolerance 1e-3,
# preconditioner ic, from tests/bench/RESULTS-overdamped.md)
OD_METHOD    ?=
DISP_MAX     ?=
OD_DT_MAX    ?=
OD_TOLERANCE ?=
STIFFNESS    ?= 1e4
H_C          ?= 0.001
H_MAX        ?= 0.05
CUTOFF       ?= hard
TANGENTIAL   ?= on
# the pump (rotational Y^C) log term, on as in LAMMPS flaglog 1 (sf-model(7), FORCES)
PUMP         ?= on
DRAG_RADIUS  ?= own
LZ           ?= $(LX)
SEED0        ?= 1
THREADS      ?= 1
RUN_FLAGS    ?=
# sampling and coarse-graining: the blocks of the inhomogeneous profiles,
# BLOCK_WIDTH a wide (or the next width that divides Ly: 4 a gives 5 a at
# Ly 50 a), particles assigned by BLOCK_ASSIGN (centre: the paper's; volume:
# the sphere-slab volume, which does not alias the particle layering)
BLOCK_WIDTH  ?= 1
BLOCK_ASSIGN ?= centre
block_width   = $(shell awk -v w='$(BLOCK_WIDTH)' -v L='$(1)' 'BEGIN{for (; w <= L; w++) if (L % w == 0) break; print w}')
block_geometry = --assign $(BLOCK_ASSIGN) -w $(call block_width,$(1))
# delta_u window half-width [a]; empty: the paper's 0.1 a, widened in boxes
# narrower than its 20 a x 20 a so that the window holds as many particles
# (0.1 x 400 / (Lx Lz), about 6 at phi 0.6; sf-fluct warns below 3)
FLUCT_EPS    ?=
fluct_eps     = $(if $(FLUCT_EPS),$(FLUCT_EPS),$(shell awk -v b='$(1)' 'BEGIN{split(b, L, ","); e = 0.1*400/(L[1]*L[3]); printf "%.4g", e < 0.1 ? 0.1 : e}'))
FLUCT_FLAGS  ?=
BIN_FLAGS    ?=
# homogeneous runs are averaged over the whole box (one block), as the paper's
# homogeneous data are: blocks of width a in a small sheared box only sample
# the particle layering (phi_k from 0.54 to 0.71 at a nominal 0.63)
HOM_BIN      ?= -n 1
GZIP         ?=
# fit and prediction
FIT_FLAGS    ?=
# FIT_FALLBACK=paper: if the fit fails (too few or too narrow data), use the
# paper's constants and say so; none: fail.
FIT_FALLBACK ?= paper
PREDICT_FLAGS ?= --least-squares
# the bands: their central probability, and whether they carry the law's
# discrepancy calibrated on the Kolmogorov flows (MODEL_ERROR=calibrated)
BAND_LEVEL   ?= 0.6827
MODEL_ERROR  ?=

# the two-harmonic validation forcing: kappa sum A_m sin(2 pi n_m y/Ly + P_m)
HARM_PHI_LIST ?=
HARM_LY       ?= $(VAL_LY)
HARM_MODES    ?= 1:1,2:0.3
# frames of the equilibration stage (the first *_SKIP_STRAIN of every run),
# kept apart from the sampled trajectory to follow the approach to steady state
EQ_SAMPLE_STRAIN ?= $(SAMPLE_STRAIN)

SEEDS := $(shell seq $(SEED0) $$(( $(SEED0) + $(REALIZATIONS) - 1 )))

# ---- derived numbers -----------------------------------------------------
# tau_lub (small-small) = (4/9) rho h_c a / eta; dt = DT_OVER_TAU tau_lub
DT := $(shell awk 'BEGIN{printf "%.10g", $(DT_OVER_TAU)*4/9*$(H_C)}')
# frames every SAMPLE_STRAIN of strain (sf-run --every-strain: right for the
# overdamped integrator's adaptive dt too)
# Kolmogorov amplitude for a largest shear rate ST: 2 pi kappa/Ly (sin),
# (2/sqrt 3) 2 pi kappa/Ly (sin3), sf-model(7), FLOWS
kol_amp  = $(shell awk 'BEGIN{printf "%.6g", $(ST)*$(1)/(2*3.14159265358979)}')
sin3_amp = $(shell awk 'BEGIN{printf "%.6g", $(ST)*$(1)*sqrt(3)/(4*3.14159265358979)}')
# harmonics: kappa = ST / max|f'| with f = sum A sin(2 pi n y/Ly + P), sampled
# finely (the flow's own maximum agrees to ~1e-5 relative)
harm_amp = $(shell echo '$(HARM_MODES)' | awk -v L=$(1) -v st=$(ST) 'BEGIN{FS=","} {m=0; \
	for (i = 0; i < 20000; i++) { y = i*L/20000; g = 0; \
	  for (j = 1; j <= NF; j++) { split($$j, p, ":"); g += p[2]*p[1]*2*3.14159265358979/L*cos(2*3.14159265358979*p[1]*y/L + (p[3]+0)*3.14159265358979/180) } \
	  if (g < 0) g = -g; if (g > m) m = g }; printf "%.6g", st/m}')

# ---- scenes, generated from the knobs above --------------------------------
# $(OUT)/scenes/FLOW-VALUE.scene. Rewritten only when its text changes, so
# changing a knob reruns exactly the runs that use it.
scene_integrator = $(if $(filter overdamped,$(INTEGRATOR)),'integrator overdamped' $(if $(OD_METHOD),'  method $(OD_METHOD)') \
	$(if $(DISP_MAX),'  disp_max $(DISP_MAX)') $(if $(OD_DT_MAX),'  dt_max $(OD_DT_MAX)') $(if $(OD_TOLERANCE),'  tolerance $(OD_TOLERANCE)'),'integrator verlet' '  dt_over_tau_lub $(DT_OVER_TAU)')
scene_text = printf '%s\n' '\# generated by pipelines/common.mk (SIZE=$(SIZE)); knobs in pipelines/README.md' \
	'flow $(1)' '  $(if $(filter shear,$(1)),shear_rate,amplitude) $(2)' $(if $(filter harmonics,$(1)),'  modes $(HARM_MODES)') \
	$(scene_integrator) \
	'effect contact' '  stiffness $(STIFFNESS)' \
	'effect lubrication' '  h_c $(H_C)' '  h_max $(H_MAX)' '  cutoff $(CUTOFF)' \
	$(if $(filter on,$(TANGENTIAL)),'effect lubrication_tangential' '  pump $(PUMP)') \
	'effect drag' '  radius $(DRAG_RADIUS)'

$(OUT)/scenes/%.scene: FORCE
	@mkdir -p $(@D)
	@$(call scene_text,$(word 1,$(subst -, ,$*)),$(word 2,$(subst -, ,$*))) > $@.tmp.$$$$ && \
	if cmp -s $@.tmp.$$$$ $@; then rm -f $@.tmp.$$$$; else mv $@.tmp.$$$$ $@; echo "scene   $@"; fi

comma := ,
FORCE:
.PHONY: FORCE

# ---- one realization: init -> equilibrate -> run -> fluct, and the profile over realizations
# run_template DIR FLOW VALUE BOX PHI SEED STRAIN SKIP_STRAIN
#   DIR/rSEED.eq.sf  the equilibration: strain SKIP_STRAIN from sf-init, a frame
#                    every EQ_SAMPLE_STRAIN (the approach to steady state); its
#                    last frame starts the sampled run (a restart is exact)
#   DIR/rSEED.sf     the sampled run: strain STRAIN - SKIP_STRAIN more, a frame
#                    every SAMPLE_STRAIN, with delta_u (sf stream)
#   DIR/rSEED.sf.time  wall, user and sys seconds of both stages
# INIT_DIR: start a run from a stored configuration instead of sf-init, when
# INIT_DIR/CASE/rSEED.lammpstrj.gz exists (CASE as under OUT: val/L100-phi0.57;
# a LAMMPS dump, gzipped, which sf-run reads as it is); pipelines/states holds
# steady states of the production study (make demo starts from them)
INIT_DIR ?=
init_state = $(if $(INIT_DIR),$(wildcard $(INIT_DIR)/$(patsubst $(OUT)/%,%,$(1))/r$(2).lammpstrj.gz))
init_flow = $(if $(filter shear,$(1)),--shear-rate $(2),--flow $(1) --amplitude $(2) $(if $(filter harmonics,$(1)),--modes $(HARM_MODES)))
define run_template
SF_RUNS   += $(1)/r$(6).sf
SF_SCENES += $(OUT)/scenes/$(2)-$(3).scene
$(1)/r$(6).eq.sf: $(OUT)/scenes/$(2)-$(3).scene $(call init_state,$(1),$(6))
	@mkdir -p $(1)
	@echo "equilibrate $$@  ($(2) $(3), phi $(5), box $(4), strain $(8))"
	@$(if $(call init_state,$(1),$(6)),cp $(call init_state,$(1),$(6)) $(1)/r$(6).init.sf, \
	  $(NICE) $(RUN_LAUNCH) $(SF_INIT) $(QUIET) --phi $(5) --box $(4) --seed $(6) $(call init_flow,$(2),$(3)) -o $(1)/r$(6).init.sf)
	@$(NICE) $(TIME) -f '%e %U %S' -o $$@.time.tmp $(RUN_LAUNCH) $(SF_RUN) $(QUIET) -j $(THREADS) $(RUN_FLAGS) \
	  --strain $(8) --every-strain $(EQ_SAMPLE_STRAIN) --initial -i $(1)/r$(6).init.sf $$< > $$@.tmp
	@mv $$@.time.tmp $$@.time && mv $$@.tmp $$@
$(1)/r$(6).sf: $(1)/r$(6).eq.sf $(OUT)/scenes/$(2)-$(3).scene
	@echo "run     $$@  ($(2) $(3), phi $(5), box $(4), strain $(8) to $(7), frame every $(SAMPLE_STRAIN) strain)"
	@$(NICE) $(TIME) -f '%e %U %S' -o $$@.time.tmp $(RUN_LAUNCH) $(SF_RUN) $(QUIET) -j $(THREADS) $(RUN_FLAGS) \
	  --strain $(shell awk 'BEGIN{print $(7) - $(8)}') --every-strain $(SAMPLE_STRAIN) -i $$< $(OUT)/scenes/$(2)-$(3).scene \
	  | $(NICE) $(SF_FLUCT) $(QUIET) -e $(call fluct_eps,$(4)) $(FLUCT_FLAGS) $(GZIP) > $$@.tmp
	@cat $$<.time $$@.time.tmp | awk '{w+=$$$$1; u+=$$$$2; s+=$$$$3} END{printf "%.2f %.2f %.2f\n", w, u, s}' > $$@.time \
	  && rm -f $$@.time.tmp && mv $$@.tmp $$@
endef

# profile_template TABLE DIR SKIP_STRAIN [GEOMETRY]: TABLE from DIR/r*.sf
# (realizations); GEOMETRY is the sf-bin block choice (default -w BLOCK_WIDTH;
# the profiles pass $(call block_geometry,LY))
define profile_template
$(1): $(foreach s,$(SEEDS),$(2)/r$(s).sf)
	@echo "bin     $$@"
	@$(NICE) $(SF_BIN) $(QUIET) $(if $(4),$(4),-w $(BLOCK_WIDTH)) --skip-strain $(3) $(BIN_FLAGS) -o $$@ $$^
endef

# sum of the wall and CPU seconds in .time files: $(call sum_time,FILES)
sum_time = cat $(1) | awk '{w+=$$1; c+=$$2+$$3} END{printf "%.2f\t%.2f\n", w, c}'

endif # SF_COMMON_MK

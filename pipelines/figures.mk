# pipelines/figures.mk — the paper's three figures, from the tables alone
# (no rule here runs a simulation: restyle pipelines/plots/*.gp and rerun).
#   make -f pipelines/figures.mk [OUT=out] [SIZE=...]     (or: make figures)
# Fig. 1  profiles of one Kolmogorov run (FIG1_LY, FIG1_PHI)
# Fig. 2  phi(J), mu(J), Theta(J) homogeneous vs inhomogeneous; the three collapses
# Fig. 3  predicted vs simulated phi, J, mu, Theta for sin^3, with the band
# Included by paper.mk (SF_PAPER_MK set) the tables keep their rules, so
# `paper` builds tables then figures in one make; alone, only the figures.
ifndef SF_PAPER_MK
SF_TABLES_ONLY := 1
endif
include $(dir $(lastword $(MAKEFILE_LIST)))common.mk
include $(PIPE)/validate.mk

FIG_DIR    ?= $(OUT)/figures
FIG1_TABLE ?= $(KOL_DIR)/L$(FIG1_LY)-phi$(FIG1_PHI).tsv
FIGURES    := $(FIG_DIR)/fig1.png $(FIG_DIR)/fig2.png $(FIG_DIR)/fig3.png
PLOTS      := $(PIPE)/plots

$(FIG_DIR)/fig1.png: $(FIG1_TABLE) $(PLOTS)/fig1.gp $(PLOTS)/common.gp
	@mkdir -p $(@D)
	@echo "figure  $@"
	@cd $(PLOTS) && $(GNUPLOT) -e "file='$(abspath $<)'; out='$(abspath $@).tmp'" fig1.gp
	@mv $@.tmp $@

$(FIG_DIR)/fig2.png: $(HOM_TABLES) $(KOL_TABLES) $(COLLAPSE) $(LAW) $(PLOTS)/fig2.gp $(PLOTS)/common.gp
	@mkdir -p $(@D)
	@echo "figure  $@"
	@cd $(PLOTS) && $(GNUPLOT) -e "hom='$(abspath $(HOM_TABLES))'; inh='$(abspath $(KOL_TABLES))'; collapse='$(abspath $(COLLAPSE))'; law='$(abspath $(LAW))'; out='$(abspath $@).tmp'" fig2.gp
	@mv $@.tmp $@

$(FIG_DIR)/fig3.png: $(VAL_TABLES) $(VAL_PREDS) $(PLOTS)/fig3.gp $(PLOTS)/common.gp
	@mkdir -p $(@D)
	@echo "figure  $@"
	@cd $(PLOTS) && $(GNUPLOT) -e "sim='$(abspath $(VAL_TABLES))'; pred='$(abspath $(VAL_PREDS))'; out='$(abspath $@).tmp'" fig3.gp
	@mv $@.tmp $@

# slice: a picture of the last configuration of that run (spheres cut by the
# plane z = Lz/2, coloured by SLICE_COLOR: vx, phi, delta_u or type) and the
# configuration itself as a LAMMPS dump, to open in OVITO, VMD or ParaView.
# Needs the trajectory (not only the tables).
SLICE_COLOR ?= vx
SLICE_RUN   ?= $(KOL_DIR)/L$(FIG1_LY)-phi$(FIG1_PHI)/r$(SEED0).sf
$(FIG_DIR)/slice.png: $(SLICE_RUN) $(PLOTS)/slice.gp $(PLOTS)/common.gp
	@mkdir -p $(@D)
	@echo "figure  $@  (and $(@D)/last.lammpstrj)"
	@$(SF_RUN) -q -n 0 --initial -i $< -o $(@D)/last.lammpstrj
	@cd $(PLOTS) && $(GNUPLOT) -e "file='$(abspath $(@D))/last.lammpstrj'; out='$(abspath $@).tmp'; color='$(SLICE_COLOR)'" slice.gp
	@mv $@.tmp $@

.PHONY: figures figures-list slice
slice: $(FIG_DIR)/slice.png
ifndef SF_PAPER_MK
figures: figures-list
endif
figures-list: $(FIGURES)
	@echo "figures in $(abspath $(FIG_DIR)):"; for f in $(FIGURES); do echo "  $$f"; done

.DEFAULT_GOAL := $(if $(SF_PAPER_MK),paper,figures)

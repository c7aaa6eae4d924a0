# pipelines/paper.mk — the paper's whole workflow: homogeneous shear,
# Kolmogorov flows, the fit, the sin^3 validation and the three figures.
#   make -f pipelines/paper.mk [SIZE=small|paper] [OUT=out] -j2     (all of it)
#   make -f pipelines/paper.mk figures                              (tables -> PNG only)
# SIZE=small (default) takes about an hour on 2 idle cores with -j2;
# SIZE=paper the paper's boxes (Lx = Lz = 20a, Ly = 50, 100, 200a), 6
# realizations and >= 500 frames each (weeks of CPU; see pipelines/README.md).
SF_PAPER_MK := 1
include $(dir $(lastword $(MAKEFILE_LIST)))common.mk
include $(PIPE)/figures.mk

.DEFAULT_GOAL := paper
.PHONY: paper figures tables
tables: homogeneous kolmogorov fit validate
paper: tables figures-list
# figures from the tables alone (no simulation, even if trajectories are gone)
figures:
	@$(MAKE) --no-print-directory -f $(PIPE)/figures.mk figures

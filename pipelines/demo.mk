# pipelines/demo.mk — `make demo`: the whole chain at a toy size, in a few
# minutes: sf-init, sf-run (Kolmogorov sin and sin^3), sf-fluct, sf-bin,
# sf-fit (the paper's law: the demo has no homogeneous data), sf-predict and the
# three figures, with each tool's progress shown. Knobs as in common.mk, e.g.
#   make -f pipelines/demo.mk OUT=/tmp/demo KOL_STRAIN=3 DEMO_JOBS=4
SIZE      ?= demo
QUIET     ?=
DEMO_JOBS ?= 2
OUT       ?= out/demo
include $(dir $(lastword $(MAKEFILE_LIST)))common.mk
# DEMO_JOBS runs share the terminal: a progress line every 10 s each, not one
# line redrawn in place (man sf.7, ENVIRONMENT)
export SF_PROGRESS_TERMINAL := 0
export SF_PROGRESS ?= 10

.DEFAULT_GOAL := demo
.PHONY: demo
demo:
	@echo "sf demo: SIZE=$(SIZE), output in $(abspath $(OUT)) ($(DEMO_JOBS) jobs)"
	@$(MAKE) --no-print-directory -j$(DEMO_JOBS) -f $(PIPE)/paper.mk SIZE=$(SIZE) OUT=$(OUT) QUIET=$(QUIET) paper slice
	@echo "prediction vs simulation: $(abspath $(OUT))/val/comparison.tsv"
	@echo "the last configuration: $(abspath $(OUT))/figures/slice.png, $(abspath $(OUT))/figures/last.lammpstrj (OVITO)"

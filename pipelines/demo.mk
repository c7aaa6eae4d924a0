# pipelines/demo.mk — `make demo`: the loop closed, in about a minute on two
# cores: the production study's sin^3 flow (20 x 100 x 20 a, mean phi 0.57)
# simulated (sf-run from two of its steady states, sf-fluct), measured
# (sf-bin, 4 a volume blocks), predicted from the forcing alone with the law
# committed from the production study (sf-predict; not fitted here, and the
# figures say so), compared, and drawn (Figs. 1 and 3, a slice), with each
# tool's progress shown. Knobs as in common.mk, e.g.
#   make -f pipelines/demo.mk OUT=/tmp/demo KOL_STRAIN=6.25 DEMO_JOBS=4
# SIZE=tiny runs the whole chain (sf-init and the fit included) in seconds.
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
	@for c in $(OUT)/val/cmp-*.tsv; do \
	  awk -F'\t' 'FNR == 1 {for (i = 1; i <= NF; i++) c[$$i] = i; next} /^#/ {next} \
	    {n++; d = $$c["phi_sim"] - $$c["phi_pred"]; e = $$c["phi_sim_err"]; s += d*d; se += e*e; k += (d*d <= e*e)} \
	    END {printf "  %s: rms phi error %.4f, against the simulation'"'"'s own error %.4f (%d of %d blocks agree within it)\n", \
	         FILENAME, sqrt(s/n), sqrt(se/n), k, n}' $$c; done
	@awk -F'\t' 'NR == 1 {for (i = 1; i <= NF; i++) c[$$i] = i; next} /^#/ {next} \
	  {printf "  %s: rms log10 J %.3f, mu %.1f%% (nrms), P %+.1f%%; targets: %s\n", $$c["case"], $$c["log10_J_rms"], \
	   100*$$c["mu_nrms"], 100*$$c["P_rel_err"], $$c["targets"]}' $(OUT)/val/comparison.tsv
	@awk '$$1 == "#" && $$2 ~ /^compare_(phi|J|mu)_in_band$$/ {sub(/^compare_/, "", $$2); sub(/_in_band$$/, "", $$2); \
	  printf "  the %s band holds the simulation in %.0f%% of blocks (%.0f%% with its error bar)\n", $$2, 100*$$3, 100*$$NF}' \
	  $$(ls $(OUT)/val/pred-*.tsv | head -n 1)
	@$(if $(filter demo,$(SIZE)),echo "  (the demo samples 2 realizations x $$(awk 'BEGIN{print $(KOL_STRAIN) - $(KOL_SKIP_STRAIN)}') strain, so its error bars are wide;"; \
	  echo "  the bands are 90%: the law's constants and its discrepancy on the production Kolmogorov flows;"; \
	  echo "  the production study, 4 x 20 strain, is in pipelines/results/production)")
	@echo "the last configuration: $(abspath $(OUT))/figures/slice.png, $(abspath $(OUT))/figures/last.lammpstrj (OVITO)"

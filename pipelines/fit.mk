# pipelines/fit.mk — sf-fit on the homogeneous and Kolmogorov tables: the law
# file and the collapse table (both sides of relations 1-3 for every block).
#   make -f pipelines/fit.mk [SIZE=...] [FIT_FLAGS=...] [FIT_FALLBACK=paper|none]
# With no homogeneous data the law is the paper's (sf-fit --law paper) and the
# collapse table is computed with it; if the fit fails and FIT_FALLBACK=paper
# the same happens, with a warning and $(OUT)/fit/FALLBACK recording why.
include $(dir $(lastword $(MAKEFILE_LIST)))common.mk
include $(PIPE)/homogeneous.mk
include $(PIPE)/kolmogorov.mk

FIT_DIR  ?= $(OUT)/fit
LAW      := $(FIT_DIR)/law.txt
COLLAPSE := $(FIT_DIR)/collapse.tsv

# FIT_LAW=FILE: a law fitted elsewhere (e.g. the law fitted on the
# SIZE=production runs) stands for this fit; its source line
# says where it was fitted, and the collapse table is computed with it.
FIT_LAW ?=
FIT_LAW_SOURCE ?= the law of $(FIT_LAW) (fitted elsewhere, not in this run)

ifndef SF_TABLES_ONLY
ifneq ($(FIT_LAW),)
$(LAW): $(FIT_LAW) $(KOL_TABLES)
	@mkdir -p $(@D)
	@echo "fit     $@  (not fitted here: $(FIT_LAW))"
	@rm -f $(FIT_DIR)/FALLBACK && grep -v '^source = ' $(FIT_LAW) > $@.tmp && echo 'source = $(FIT_LAW_SOURCE)' >> $@.tmp
	@$(SF_FIT) $(QUIET) --law $@.tmp -o /dev/null
	@sets=$$(awk '$$2 == "=" && $$4 == "+-" {printf " --set %s=%s", $$1, $$3}' $@.tmp); \
	if [ -n "$(strip $(KOL_TABLES))" ]; then $(SF_FIT) $(QUIET) --fit none $$sets $(KOL_TABLES) -o /dev/null -c $(COLLAPSE); fi \
	  && mv $@.tmp $@
else
# sf-fit writes both files; the collapse table is a by-product of the law.
$(LAW): $(HOM_TABLES) $(KOL_TABLES)
	@mkdir -p $(@D)
	@rm -f $(FIT_DIR)/FALLBACK
	@if [ -z "$(HOM_TABLES)" ]; then \
	  echo "fit     $@  (no homogeneous data: the paper's law)"; \
	  $(SF_FIT) $(QUIET) --law paper -o $@.tmp && \
	  $(SF_FIT) $(QUIET) --fit none $(KOL_TABLES) -o /dev/null -c $(COLLAPSE) && \
	  echo "no homogeneous data" > $(FIT_DIR)/FALLBACK && mv $@.tmp $@; \
	else \
	  echo "fit     $@  ($(words $(HOM_TABLES)) homogeneous + $(words $(KOL_TABLES)) Kolmogorov tables)"; \
	  if $(SF_FIT) $(QUIET) $(FIT_FLAGS) $^ -o $@.tmp -c $(COLLAPSE) 2> $(FIT_DIR)/fit.log; then \
	    mv $@.tmp $@; \
	  elif [ "$(FIT_FALLBACK)" = paper ]; then \
	    cat $(FIT_DIR)/fit.log >&2; \
	    echo "fit     warning: the fit failed; using the paper's law (FIT_FALLBACK=paper)" >&2; \
	    { echo "fit failed:"; cat $(FIT_DIR)/fit.log; } > $(FIT_DIR)/FALLBACK; \
	    $(SF_FIT) $(QUIET) --law paper -o $@.tmp && \
	    $(SF_FIT) $(QUIET) --fit none $^ -o /dev/null -c $(COLLAPSE) && mv $@.tmp $@; \
	  else cat $(FIT_DIR)/fit.log >&2; exit 1; fi; \
	fi
endif
$(COLLAPSE): $(LAW)
	@test -f $@ || [ -z "$(strip $(HOM_TABLES)$(KOL_TABLES))" ] || { echo "fit: $@ missing after sf-fit" >&2; exit 1; }

endif

# The law's discrepancy on the flows it can be calibrated on without seeing
# the validation forcings: the Kolmogorov runs predicted from their forcing
# alone (as the validation cases are), the rms over all their blocks of
# phi_sim - phi_pred, ln J_sim - ln J_pred and ln mu_sim - ln mu_pred (J and mu
# as compared: on the blocks, J from block velocities). sf-predict
# --model-error adds it to the bands (MODEL_ERROR=calibrated in validate.mk).
# A law fitted elsewhere (FIT_LAW) brings its own calibration, beside it.
ifneq ($(FIT_LAW),)
MODEL_ERR ?= $(dir $(FIT_LAW))model-error.txt
else
MODEL_ERR ?= $(FIT_DIR)/model-error.txt
endif
ifndef SF_TABLES_ONLY
# Calibrated on the Kolmogorov flows of the validation cases' L_y (the
# discrepancy grows as L_y shrinks: nonlocal effects span a few a).
MODEL_ERR_TABLES ?= $(filter $(KOL_DIR)/L$(VAL_LY)-%,$(KOL_TABLES))
ifeq ($(FIT_LAW),)
$(MODEL_ERR): $(LAW) $(MODEL_ERR_TABLES)
	@mkdir -p $(FIT_DIR)/calibration
	@echo "fit     $@  (the law's discrepancy on $(words $(MODEL_ERR_TABLES)) Kolmogorov flows)"
	@test -n "$(strip $(MODEL_ERR_TABLES))" || { echo "fit: $@ needs Kolmogorov tables at L_y $(VAL_LY) (KOL_LY_LIST, KOL_PHI_LIST)" >&2; exit 1; }
	@for t in $(MODEL_ERR_TABLES); do \
	  c=$(FIT_DIR)/calibration/cmp-$$(basename $$t); \
	  $(NICE) $(SF_PREDICT) -q --law $(LAW) $(PREDICT_FLAGS) --compare $$t --comparison $$c \
	    -o $(FIT_DIR)/calibration/pred-$$(basename $$t) || exit 1; \
	done
	@awk -F'\t' 'function ok(x) {return x ~ /^[0-9.eE+-]+$$/ && x + 0 > 0} \
	  FNR == 1 {for (i = 1; i <= NF; i++) c[$$i] = i; nf++; next} /^#/ {next} \
	  {if (ok($$c["phi_sim"]) && ok($$c["phi_pred"])) {n++; d = $$c["phi_sim"] - $$c["phi_pred"]; sp += d*d} \
	   if (ok($$c["J_sim"]) && ok($$c["J_pred"])) {d = log($$c["J_sim"] / $$c["J_pred"]); sj += d*d; nj++} \
	   if (ok($$c["mu_sim"]) && ok($$c["mu_pred"])) {d = log($$c["mu_sim"] / $$c["mu_pred"]); sm += d*d; nm++}} \
	  END {printf "# the law'"'"'s discrepancy, one sigma, on %d blocks of %d Kolmogorov flows predicted from their forcing alone\n", n, nf; \
	       printf "# (rms of phi_sim - phi_pred; of ln J_sim - ln J_pred over %d blocks; of ln mu over %d): sf-predict --model-error\n", nj, nm; \
	       printf "phi=%.6g,J=%.6g,mu=%.6g\n", sqrt(sp/n), sqrt(sj/nj), sqrt(sm/nm)}' \
	  $(foreach t,$(MODEL_ERR_TABLES),$(FIT_DIR)/calibration/cmp-$(notdir $(t))) > $@.tmp && mv $@.tmp $@
endif
endif

.PHONY: fit
fit: $(LAW) $(COLLAPSE)

.DEFAULT_GOAL := fit

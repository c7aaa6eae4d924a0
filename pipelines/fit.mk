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

.PHONY: fit
fit: $(LAW) $(COLLAPSE)

.DEFAULT_GOAL := fit

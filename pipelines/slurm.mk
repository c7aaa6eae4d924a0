# pipelines/slurm.mk — the paper's workflow on a Slurm cluster, every
# simulation as one task of a single job array:
#   make -f pipelines/slurm.mk SIZE=paper OUT=/shared/sf ARRAY_MAX=64 \
#        SLURM_FLAGS='--partition=normal --time=24:00:00'
# 1. the scenes are written, and every run (sf-init | sf-run | sf-fluct, one
#    realization of one case) not yet done is listed in $(OUT)/slurm/runs.txt;
# 2. $(OUT)/slurm/array.sbatch is submitted with sbatch --wait as the array
#    1-N%ARRAY_MAX (at most ARRAY_MAX tasks at once); task k makes run k with
#    this same make file and knobs, LAUNCH=local, logging to
#    $(OUT)/slurm/task-JOB_k.log;
# 3. when the array is done, the tables, fit, predictions and figures are made
#    here (minutes of CPU), exactly as `make -f pipelines/paper.mk` would.
# OUT must be on a file system every node sees; a failed task leaves its run
# missing, so running the same command again submits only what is missing.
# ARRAY_MAX (default 100) should stay within the cluster's MaxArraySize and
# the share the queue allows. SLURM_ARRAY_FLAGS go to sbatch alone.
include $(dir $(lastword $(MAKEFILE_LIST)))paper.mk

SLURM_DIR  ?= $(OUT)/slurm
ARRAY_MAX  ?= 100
SBATCH     ?= sbatch
SLURM_ARRAY_FLAGS ?=

.DEFAULT_GOAL := slurm
.PHONY: slurm slurm-array
slurm: slurm-array
	@$(MAKE) --no-print-directory -f $(PIPE)/paper.mk $(MAKEOVERRIDES) LAUNCH=local paper

slurm-array: $(sort $(SF_SCENES))
	@mkdir -p $(SLURM_DIR)
	@rm -f $(SLURM_DIR)/runs.txt.tmp; for r in $(SF_RUNS); do [ -f "$$r" ] || echo "$$r" >> $(SLURM_DIR)/runs.txt.tmp; done; \
	touch $(SLURM_DIR)/runs.txt.tmp && mv $(SLURM_DIR)/runs.txt.tmp $(SLURM_DIR)/runs.txt; \
	n=$$(wc -l < $(SLURM_DIR)/runs.txt); \
	if [ "$$n" -eq 0 ]; then echo "slurm   every run is done"; exit 0; fi; \
	{ echo '#!/bin/sh'; \
	  echo '#SBATCH --job-name=sf-runs'; \
	  echo '#SBATCH --ntasks=1'; \
	  echo '#SBATCH --cpus-per-task=$(THREADS)'; \
	  echo '#SBATCH --output=$(abspath $(SLURM_DIR))/task-%A_%a.log'; \
	  echo 'run=$$(sed -n "$${SLURM_ARRAY_TASK_ID}p" $(abspath $(SLURM_DIR))/runs.txt)'; \
	  echo 'cd $(CURDIR) && exec $(MAKE) --no-print-directory -f $(PIPE)/paper.mk $(MAKEOVERRIDES) LAUNCH=local "$$run"'; \
	} > $(SLURM_DIR)/array.sbatch; \
	echo "slurm   $$n runs as the job array 1-$$n%$(ARRAY_MAX) ($(SLURM_DIR)/array.sbatch), waiting for it"; \
	$(SBATCH) --wait --array=1-$$n%$(ARRAY_MAX) $(SLURM_FLAGS) $(SLURM_ARRAY_FLAGS) $(SLURM_DIR)/array.sbatch; \
	st=$$?; missing=0; for r in $$(cat $(SLURM_DIR)/runs.txt); do [ -f "$$r" ] || missing=$$((missing + 1)); done; \
	if [ "$$missing" -gt 0 ]; then echo "slurm   $$missing of $$n runs failed: see $(SLURM_DIR)/task-*.log; run again to resubmit them" >&2; exit 1; fi; \
	exit $$st

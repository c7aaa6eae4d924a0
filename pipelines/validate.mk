# pipelines/validate.mk — the paper's Fig. 3 test: sin^3 forcing at each mean
# phi of VAL_PHI_LIST in a box LX x VAL_LY x LZ (data not used in the fit),
# simulated, then predicted by sf-predict from the fitted law, with the band
# from the law's uncertainties (BANDS samples) and the comparison.
#   make -f pipelines/validate.mk [SIZE=...]
# Output: $(OUT)/val/LLY-phiPHI.tsv (simulated profile),
#         $(OUT)/val/pred-LLY-phiPHI.tsv (prediction; '# compare_*' header lines),
#         $(OUT)/val/comparison.tsv (one row per case: RMS/max errors of phi, J, mu, Theta).
include $(dir $(lastword $(MAKEFILE_LIST)))common.mk
include $(PIPE)/fit.mk

VAL_DIR    ?= $(OUT)/val
# the predictions (and their comparison) go to PRED_DIR: another law or
# PREDICT_FLAGS can predict the same simulations beside these
PRED_DIR   ?= $(VAL_DIR)
VAL_TABLES := $(foreach p,$(VAL_PHI_LIST),$(VAL_DIR)/L$(VAL_LY)-phi$(p).tsv)
SIN3_PREDS := $(foreach p,$(VAL_PHI_LIST),$(PRED_DIR)/pred-L$(VAL_LY)-phi$(p).tsv)
HARM_PREDS := $(foreach p,$(HARM_PHI_LIST),$(PRED_DIR)/pred-harm-L$(HARM_LY)-phi$(p).tsv)
VAL_PREDS  := $(SIN3_PREDS) $(HARM_PREDS)
VAL_COMPARISON := $(PRED_DIR)/comparison.tsv
# the two-harmonic forcing (HARM_MODES) at HARM_PHI_LIST, box LX x HARM_LY x LZ
HARM_TABLES := $(foreach p,$(HARM_PHI_LIST),$(VAL_DIR)/harm-L$(HARM_LY)-phi$(p).tsv)

ifndef SF_TABLES_ONLY
$(foreach p,$(VAL_PHI_LIST),$(foreach s,$(SEEDS),$(eval $(call run_template,$(VAL_DIR)/L$(VAL_LY)-phi$(p),sin3,$(call sin3_amp,$(VAL_LY)),$(LX)$(comma)$(VAL_LY)$(comma)$(LZ),$(p),$(s),$(KOL_STRAIN),$(KOL_SKIP_STRAIN)))))
$(foreach p,$(VAL_PHI_LIST),$(eval $(call profile_template,$(VAL_DIR)/L$(VAL_LY)-phi$(p).tsv,$(VAL_DIR)/L$(VAL_LY)-phi$(p),$(KOL_SKIP_STRAIN),$(call block_geometry,$(VAL_LY)))))
$(foreach p,$(HARM_PHI_LIST),$(foreach s,$(SEEDS),$(eval $(call run_template,$(VAL_DIR)/harm-L$(HARM_LY)-phi$(p),harmonics,$(call harm_amp,$(HARM_LY)),$(LX)$(comma)$(HARM_LY)$(comma)$(LZ),$(p),$(s),$(KOL_STRAIN),$(KOL_SKIP_STRAIN)))))
$(foreach p,$(HARM_PHI_LIST),$(eval $(call profile_template,$(VAL_DIR)/harm-L$(HARM_LY)-phi$(p).tsv,$(VAL_DIR)/harm-L$(HARM_LY)-phi$(p),$(KOL_SKIP_STRAIN),$(call block_geometry,$(HARM_LY)))))

# The prediction is for the simulated case: sf-predict --compare takes Ly, the
# box's actual mean phi, the forcing, the drag and the block width from the
# profile's header; bands only when the law carries uncertainties. The
# block-by-block comparison goes to cmp-*.tsv.
# MODEL_ERROR=calibrated: the bands also carry the law's discrepancy on the
# Kolmogorov flows ($(FIT_DIR)/model-error.txt, fit.mk), at BAND_LEVEL
$(PRED_DIR)/pred-%.tsv: $(VAL_DIR)/%.tsv $(LAW) $(if $(filter calibrated,$(MODEL_ERROR)),$(MODEL_ERR))
	@mkdir -p $(@D)
	@echo "predict $@"
	@bands=$$(awk '($$4=="+-" && $$5+0 > 0) || ($$1 ~ /^(phi_power|mu_J)\.[a-zA-Z_]+\.sigma$$/ && $$3+0 > 0) {print "--bands $(BANDS)"; exit}' $(LAW)); \
	me=$(if $(filter calibrated,$(MODEL_ERROR)),"--model-error $$(grep -v '^#' $(MODEL_ERR))"); \
	$(NICE) $(SF_PREDICT) $(QUIET) --law $(LAW) $$bands --band-level $(BAND_LEVEL) $$me $(PREDICT_FLAGS) \
	  --compare $< --comparison $(PRED_DIR)/cmp-$*.tsv -o $@

$(VAL_COMPARISON): $(VAL_PREDS) $(PIPE)/comparison.sh
	@echo "compare $@"
	@sh $(PIPE)/comparison.sh $(VAL_PREDS) > $@.tmp && mv $@.tmp $@

endif

.PHONY: validate harmonics-sim
validate: $(VAL_PREDS) $(VAL_COMPARISON)
harmonics-sim: $(HARM_TABLES)

.DEFAULT_GOAL := validate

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
VAL_TABLES := $(foreach p,$(VAL_PHI_LIST),$(VAL_DIR)/L$(VAL_LY)-phi$(p).tsv)
VAL_PREDS  := $(foreach p,$(VAL_PHI_LIST),$(VAL_DIR)/pred-L$(VAL_LY)-phi$(p).tsv) \
              $(foreach p,$(HARM_PHI_LIST),$(VAL_DIR)/pred-harm-L$(HARM_LY)-phi$(p).tsv)
VAL_COMPARISON := $(VAL_DIR)/comparison.tsv
# the two-harmonic forcing (HARM_MODES) at HARM_PHI_LIST, box LX x HARM_LY x LZ
HARM_TABLES := $(foreach p,$(HARM_PHI_LIST),$(VAL_DIR)/harm-L$(HARM_LY)-phi$(p).tsv)

ifndef SF_TABLES_ONLY
$(foreach p,$(VAL_PHI_LIST),$(foreach s,$(SEEDS),$(eval $(call run_template,$(VAL_DIR)/L$(VAL_LY)-phi$(p),sin3,$(call sin3_amp,$(VAL_LY)),$(LX)$(comma)$(VAL_LY)$(comma)$(LZ),$(p),$(s),$(KOL_STRAIN),$(KOL_SKIP_STRAIN)))))
$(foreach p,$(VAL_PHI_LIST),$(eval $(call profile_template,$(VAL_DIR)/L$(VAL_LY)-phi$(p).tsv,$(VAL_DIR)/L$(VAL_LY)-phi$(p),$(KOL_SKIP_STRAIN))))
$(foreach p,$(HARM_PHI_LIST),$(foreach s,$(SEEDS),$(eval $(call run_template,$(VAL_DIR)/harm-L$(HARM_LY)-phi$(p),harmonics,$(call harm_amp,$(HARM_LY)),$(LX)$(comma)$(HARM_LY)$(comma)$(LZ),$(p),$(s),$(KOL_STRAIN),$(KOL_SKIP_STRAIN)))))
$(foreach p,$(HARM_PHI_LIST),$(eval $(call profile_template,$(VAL_DIR)/harm-L$(HARM_LY)-phi$(p).tsv,$(VAL_DIR)/harm-L$(HARM_LY)-phi$(p),$(KOL_SKIP_STRAIN))))

# The prediction is for the simulated case: sf-predict --compare takes Ly, the
# box's actual mean phi, the forcing, the drag and the block width from the
# profile's header; bands only when the law carries uncertainties. The
# block-by-block comparison goes to cmp-*.tsv.
$(VAL_DIR)/pred-%.tsv: $(VAL_DIR)/%.tsv $(LAW)
	@echo "predict $@"
	@bands=$$(awk '$$4=="+-" && $$5+0 > 0 {print "--bands $(BANDS)"; exit}' $(LAW)); \
	$(NICE) $(SF_PREDICT) $(QUIET) --law $(LAW) $$bands $(PREDICT_FLAGS) \
	  --compare $< --comparison $(VAL_DIR)/cmp-$*.tsv -o $@

$(VAL_COMPARISON): $(VAL_PREDS) $(PIPE)/comparison.sh
	@echo "compare $@"
	@sh $(PIPE)/comparison.sh $(VAL_PREDS) > $@.tmp && mv $@.tmp $@

endif

.PHONY: validate harmonics-sim
validate: $(VAL_PREDS) $(VAL_COMPARISON)
harmonics-sim: $(HARM_TABLES)

.DEFAULT_GOAL := validate

# pipelines/kolmogorov.mk — Kolmogorov flow kappa sin(2 pi y/Ly) at each mean
# phi of KOL_PHI_LIST and each Ly of KOL_LY_LIST (box LX x Ly x LZ), with
# REALIZATIONS runs each -> sf-fluct -> sf-bin over realizations.
# kappa is set so that the largest imposed shear rate 2 pi kappa/Ly is ST.
#   make -f pipelines/kolmogorov.mk [SIZE=small|paper] [OUT=out] -j2
# Output: $(OUT)/kol/LLY-phiPHI.tsv, trajectories in $(OUT)/kol/LLY-phiPHI/.
include $(dir $(lastword $(MAKEFILE_LIST)))common.mk

KOL_DIR    ?= $(OUT)/kol
KOL_TABLES := $(foreach L,$(KOL_LY_LIST),$(foreach p,$(KOL_PHI_LIST),$(KOL_DIR)/L$(L)-phi$(p).tsv))

ifndef SF_TABLES_ONLY
$(foreach L,$(KOL_LY_LIST),$(foreach p,$(KOL_PHI_LIST),$(foreach s,$(SEEDS),$(eval $(call run_template,$(KOL_DIR)/L$(L)-phi$(p),kolmogorov,$(call kol_amp,$(L)),$(LX)$(comma)$(L)$(comma)$(LZ),$(p),$(s),$(KOL_STRAIN),$(KOL_SKIP_STRAIN))))))
$(foreach L,$(KOL_LY_LIST),$(foreach p,$(KOL_PHI_LIST),$(eval $(call profile_template,$(KOL_DIR)/L$(L)-phi$(p).tsv,$(KOL_DIR)/L$(L)-phi$(p),$(KOL_SKIP_STRAIN)))))
endif

.PHONY: kolmogorov
kolmogorov: $(KOL_TABLES)

.DEFAULT_GOAL := kolmogorov

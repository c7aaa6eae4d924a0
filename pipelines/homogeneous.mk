# pipelines/homogeneous.mk — simple shear (Lees-Edwards) at each phi of
# HOM_PHI_LIST, REALIZATIONS runs each -> sf-fluct -> sf-bin over realizations:
# the homogeneous mu(J), phi(J), Theta(J).
#   make -f pipelines/homogeneous.mk [SIZE=small|paper] [OUT=out] -j2
# Output: $(OUT)/hom/phiPHI.tsv (profile table, every block a homogeneous
# sample), $(OUT)/hom/phiPHI/rSEED.sf (trajectories, .time = wall/CPU seconds).
include $(dir $(lastword $(MAKEFILE_LIST)))common.mk

HOM_DIR    ?= $(OUT)/hom
HOM_TABLES := $(foreach p,$(HOM_PHI_LIST),$(HOM_DIR)/phi$(p).tsv)

ifndef SF_TABLES_ONLY
$(foreach p,$(HOM_PHI_LIST),$(foreach s,$(SEEDS),$(eval $(call run_template,$(HOM_DIR)/phi$(p),shear,$(ST),$(HOM_BOX),$(p),$(s),$(HOM_STRAIN),$(HOM_SKIP_STRAIN)))))
$(foreach p,$(HOM_PHI_LIST),$(eval $(call profile_template,$(HOM_DIR)/phi$(p).tsv,$(HOM_DIR)/phi$(p),$(HOM_SKIP_STRAIN),$(HOM_BIN))))
endif

.PHONY: homogeneous
homogeneous: $(HOM_TABLES)

.DEFAULT_GOAL := homogeneous

# The pipeline rules (run by pipelines/map.mk; not meant to be called by hand).
# Every stage writes $(W)/<stage>/ with its manifest.json last; each rule depends on the
# upstream manifests, the stage's binary and a file holding its options, so a changed option
# re-runs that stage and what follows, and nothing else.
SHELL := bash
.SHELLFLAGS := -eu -o pipefail -c
.DELETE_ON_ERROR:
MAKEFLAGS += --no-builtin-rules

W := $(OUT)/work

# ---- 1. The log -------------------------------------------------------------------------------
ifeq ($(DATA),)
LOG := $(W)/log
OPTS_sim := $(SIM_OPTS) --seed $(SEED)
$(LOG)/manifest.json: $(WORLD) $(BIN)/strata-sim $(W)/sim.opts
	$(BIN)/strata-sim $(WORLD) $(OPTS_sim) --out $(LOG)
else ifneq ($(wildcard $(DATA)/manifest.json),)
LOG := $(DATA)
else
LOG := $(W)/log
IMPORT_KIND := $(strip \
  $(if $(filter %.bag %.mcap %.db3,$(DATA)),bag,\
  $(if $(wildcard $(DATA)/metadata.yaml),bag,\
  $(if $(filter %.clf %.log %.log.gz %.clf.gz,$(DATA)),carmen,\
  $(if $(wildcard $(DATA)/rgb.txt),tum,\
  $(if $(wildcard $(DATA)/intrinsics.txt),icl,\
  $(if $(wildcard $(DATA)/associations.txt),tum,)))))))
ifeq ($(IMPORT_KIND),)
$(error DATA=$(DATA) is neither a strata log folder, a ROS bag (.bag, .mcap, .db3 or a rosbag2 folder), a CARMEN log, nor a TUM/ICL RGB-D folder)
endif
OPTS_import := $(IMPORT_OPTS)
$(LOG)/manifest.json: $(DATA) $(BIN)/strata-import $(W)/import.opts
	$(BIN)/strata-import $(IMPORT_KIND) $(DATA) $(OPTS_import) --out $(LOG)
endif

.PHONY: log print-log print-pipeline session bundle FORCE
log: $(LOG)/manifest.json
print-log:
	@echo $(LOG)
# The pipeline the log's sensors call for (PIPELINE=auto): full, laser or rgbd.
print-pipeline: $(LOG)/manifest.json
	@laser=$$(grep -c '"laser": true' "$(LOG)/manifest.json" || true); \
	 rgbd=$$(grep -c '"rgbd": true' "$(LOG)/manifest.json" || true); \
	 if [ "$$laser" -gt 0 ] && [ "$$rgbd" -gt 0 ]; then echo full; \
	 elif [ "$$laser" -gt 0 ]; then echo laser; \
	 elif [ "$$rgbd" -gt 0 ]; then echo rgbd; \
	 else echo "map: $(LOG)/manifest.json has neither laser nor RGB-D data" >&2; exit 1; fi

# ---- 2. The stages of the chosen pipeline ------------------------------------------------------
# Each pipeline file adds its stage folders to BUNDLE_STAGES, in order.
BUNDLE_STAGES :=
ifneq ($(PIPELINE),)
include pipelines/$(PIPELINE).mk
endif

# One session of several (pipelines/sessions.mk): its front end through its own optimize.
session: $(W)/optimize/manifest.json

# ---- 3. The bundle -----------------------------------------------------------------------------
OPTS_bundle := $(BUNDLE_OPTS)
$(OUT)/manifest.json: $(addsuffix /manifest.json,$(BUNDLE_STAGES)) $(BIN)/strata-bundle \
                      $(W)/bundle.opts
	$(BIN)/strata-bundle $(BUNDLE_STAGES) $(OPTS_bundle) --out $(OUT)
bundle: $(OUT)/manifest.json

# A stage's options file changes only when its options do (OPTS_<stage>).
$(W)/%.opts: FORCE
	@mkdir -p $(@D); echo '$(OPTS_$*)' | cmp -s - $@ || echo '$(OPTS_$*)' > $@
FORCE:

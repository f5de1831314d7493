# The RGB-D pipeline (a Kinect alone, as in the TUM and ICL recordings):
# extract -> match (visual) -> loopclose (visual) -> optimize -> cloudfuse [-> label].
# Options: EXTRACT_OPTS, VISUAL_MATCH_OPTS, VISUAL_LOOPCLOSE_OPTS, VISUAL_OPTIMIZE_OPTS,
# CLOUDFUSE_OPTS.
OPTS_extract := $(EXTRACT_OPTS)
OPTS_vmatch := $(VISUAL_MATCH_OPTS)
OPTS_vloopclose := $(VISUAL_LOOPCLOSE_OPTS)
# Visual loops are verified by RANSAC alone, and a few of them join look-alike places: the
# optimiser down-weights loops that disagree with the rest (DCS; the simulated ward's figures
# with and without it: bench/results.rgbd.txt).
VISUAL_OPTIMIZE_OPTS ?= --robust dcs
OPTS_voptimize := $(VISUAL_OPTIMIZE_OPTS)
# The map's z comes from keyframe 0's floor and the fused floor tilts with the trajectory's pitch
# and roll drift, beyond the ground band over a room (the cabinet: bench/results.rgbd.txt): the
# floor is a fitted plane.
CLOUDFUSE_OPTS ?= --floor-plane true
OPTS_cloudfuse := $(CLOUDFUSE_OPTS)

$(W)/extract/manifest.json: $(LOG)/manifest.json $(BIN)/strata-extract $(W)/extract.opts
	$(BIN)/strata-extract $(LOG) $(OPTS_extract) --out $(W)/extract

$(W)/vmatch/manifest.json: $(W)/extract/manifest.json $(BIN)/strata-match $(W)/vmatch.opts
	$(BIN)/strata-match $(W)/extract --sensor visual $(OPTS_vmatch) --out $(W)/vmatch

$(W)/vloopclose/manifest.json: $(W)/vmatch/manifest.json $(W)/extract/manifest.json \
                               $(BIN)/strata-loopclose $(W)/vloopclose.opts
	$(BIN)/strata-loopclose $(W)/vmatch $(W)/extract --sensor visual $(OPTS_vloopclose) \
	  --out $(W)/vloopclose

$(W)/voptimize/manifest.json: $(W)/vloopclose/manifest.json $(BIN)/strata-optimize \
                              $(W)/voptimize.opts
	$(BIN)/strata-optimize $(W)/vloopclose $(OPTS_voptimize) --out $(W)/voptimize

$(W)/cloudfuse/manifest.json: $(W)/voptimize/manifest.json $(W)/extract/manifest.json \
                              $(BIN)/strata-cloudfuse $(W)/cloudfuse.opts
	$(BIN)/strata-cloudfuse $(W)/voptimize $(W)/extract $(OPTS_cloudfuse) --out $(W)/cloudfuse

BUNDLE_STAGES += $(W)/vmatch $(W)/vloopclose $(W)/voptimize $(W)/cloudfuse

LABEL_TRAJECTORY := $(W)/voptimize
LABEL_GRID :=
include pipelines/semantic.mk

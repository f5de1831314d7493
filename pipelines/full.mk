# The full pipeline (laser + RGB-D + odometry, as on the paper's wheelchair): the laser graph
# SLAM gives the trajectory and the grid, closed by the loops of both sensors; the RGB-D
# keyframes, placed on that trajectory, give the point cloud and the semantic markers.
#
#   log -> match -> loopclose (laser loops: scan-to-submap branch and bound)
#   log -> extract (RGB-D keyframes, node clouds) -> vloopclose (visual loops: strata-loopclose
#     --sensor visual without a front end: bag of words, Bayes filter, RANSAC; runs beside the
#     laser stages)
#   loopclose + extract + vloopclose + log -> merge (stages/merge): visual pairs (RANSAC + ICP)
#     and visual loops moved to the base frame, projected to SE(2) with their covariance and
#     attached to the laser keyframes nearest in stamp; every loop of either sensor checked by the
#     other (a visual loop against the laser front end's drift window and the scans; a laser loop
#     against the camera; contradicted: rejected), the rest scored by one robust solve, each
#     sensor's information scaled by its estimated variance components; loops.json (v2) lists
#     both sensors' candidates, which sensor found each, the other's verdict and the outcome
#   merge -> optimize (--robust dcs: a false loop of either sensor is set aside) -> rasterize
#   rasterize/trajectory.tum + extract -> cloudfuse: every keyframe at the optimised base pose
#     interpolated at its stamp (SE(2) lifted to SE(3), z up) x base_from_camera of the log, so
#     cloud.pcd / octomap.bt / octomap.ot are in the grid's map frame
#   -> label (semantic.mk) along the same trajectory, on the same grid
# Options: those of laser.mk and semantic.mk, EXTRACT_OPTS, VISUAL_LOOPCLOSE_OPTS, MERGE_OPTS,
# CLOUDFUSE_OPTS, VISUAL_EDGES (1 default, 0: the laser graph alone, no merge), VISUAL_LOOPS (1
# default, 0: no visual loops). Measured (bench/results.fusion.txt): on the 30-s simulated ward
# (tests/fullpipe) and the ward's three routes x seeds 1-3 the visual loops beat the laser graph.
VISUAL_EDGES ?= 1
VISUAL_LOOPS ?= 1
ifeq ($(VISUAL_EDGES),1)
OPTIMIZE_INPUT := $(W)/merge
# One robust back end over the loops of both sensors.
LASER_OPTIMIZE_OPTS ?= --robust dcs
endif
include pipelines/laser.mk

OPTS_extract := $(EXTRACT_OPTS)
OPTS_merge := $(MERGE_OPTS)
OPTS_cloudfuse := $(CLOUDFUSE_OPTS)

ifeq ($(VISUAL_LOOPS),1)
# Candidates within merge's pair window (--visual-window, 3) are pairs, which merge skips as
# loops: not verified.
OPTS_vloopclose := --joined-window 3 $(VISUAL_LOOPCLOSE_OPTS)
MERGE_LOOPS := $(W)/vloopclose
$(W)/vloopclose/manifest.json: $(W)/extract/manifest.json $(BIN)/strata-loopclose \
                               $(W)/vloopclose.opts
	$(BIN)/strata-loopclose $(W)/extract $(W)/extract --sensor visual $(OPTS_vloopclose) \
	  --out $(W)/vloopclose
endif

$(W)/merge/manifest.json: $(W)/loopclose/manifest.json $(W)/extract/manifest.json \
                          $(if $(MERGE_LOOPS),$(MERGE_LOOPS)/manifest.json) \
                          $(LOG)/manifest.json $(BIN)/strata-merge $(W)/merge.opts
	$(BIN)/strata-merge $(W)/loopclose $(W)/extract $(LOG) \
	  $(if $(MERGE_LOOPS),--visual-loops $(MERGE_LOOPS)) $(OPTS_merge) --out $(W)/merge

$(W)/extract/manifest.json: $(LOG)/manifest.json $(BIN)/strata-extract $(W)/extract.opts
	$(BIN)/strata-extract $(LOG) $(OPTS_extract) --out $(W)/extract

$(W)/cloudfuse/manifest.json: $(W)/rasterize/manifest.json $(W)/extract/manifest.json \
                              $(BIN)/strata-cloudfuse $(W)/cloudfuse.opts
	$(BIN)/strata-cloudfuse $(W)/rasterize/trajectory.tum $(W)/extract $(OPTS_cloudfuse) \
	  --out $(W)/cloudfuse

# After loopclose: the bundle's loops.json is merge's (both sensors' loops).
ifeq ($(VISUAL_EDGES),1)
BUNDLE_STAGES += $(W)/merge
endif
BUNDLE_STAGES += $(W)/cloudfuse

LABEL_TRAJECTORY := $(W)/rasterize
LABEL_GRID := $(W)/rasterize
include pipelines/semantic.mk

# The full pipeline (laser + RGB-D + odometry, as on the paper's wheelchair): the laser graph
# SLAM gives the trajectory and the grid; the RGB-D keyframes, placed on that trajectory, give
# the point cloud and the semantic markers.
#
#   log -> match -> loopclose [-> merge] -> optimize -> rasterize (laser.mk: SE(2) graph, grid,
#     trajectory)
#   log -> extract (RGB-D keyframes, node clouds)
#   loopclose + extract + log -> merge (stages/merge): visual pair constraints moved to the base
#     frame, projected to SE(2) with their covariance and attached to the laser keyframes nearest
#     in stamp, in the graph optimize reads (VISUAL_EDGES=0: the laser graph alone)
#   rasterize/trajectory.tum + extract -> cloudfuse: every keyframe at the optimised base pose
#     interpolated at its stamp (SE(2) lifted to SE(3), z up) x base_from_camera of the log, so
#     cloud.pcd / octomap.bt / octomap.ot are in the grid's map frame
#   -> label (semantic.mk) along the same trajectory, on the same grid
# Options: those of laser.mk and semantic.mk, EXTRACT_OPTS, MERGE_OPTS, CLOUDFUSE_OPTS,
# VISUAL_EDGES (1 default, 0 off). Ward log, seed 1: trajectory ATE 0.083 m without the visual
# edges, 0.024 m with them.
VISUAL_EDGES ?= 1
ifeq ($(VISUAL_EDGES),1)
OPTIMIZE_INPUT := $(W)/merge
endif
include pipelines/laser.mk

OPTS_extract := $(EXTRACT_OPTS)
OPTS_merge := $(MERGE_OPTS)
OPTS_cloudfuse := $(CLOUDFUSE_OPTS)

$(W)/merge/manifest.json: $(W)/loopclose/manifest.json $(W)/extract/manifest.json \
                          $(LOG)/manifest.json $(BIN)/strata-merge $(W)/merge.opts
	$(BIN)/strata-merge $(W)/loopclose $(W)/extract $(LOG) $(OPTS_merge) --out $(W)/merge

$(W)/extract/manifest.json: $(LOG)/manifest.json $(BIN)/strata-extract $(W)/extract.opts
	$(BIN)/strata-extract $(LOG) $(OPTS_extract) --out $(W)/extract

$(W)/cloudfuse/manifest.json: $(W)/rasterize/manifest.json $(W)/extract/manifest.json \
                              $(BIN)/strata-cloudfuse $(W)/cloudfuse.opts
	$(BIN)/strata-cloudfuse $(W)/rasterize/trajectory.tum $(W)/extract $(OPTS_cloudfuse) \
	  --out $(W)/cloudfuse

BUNDLE_STAGES += $(W)/cloudfuse

LABEL_TRAJECTORY := $(W)/rasterize
LABEL_GRID := $(W)/rasterize
include pipelines/semantic.mk

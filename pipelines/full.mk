# The full pipeline (laser + RGB-D + odometry, as on the paper's wheelchair): the laser graph
# SLAM gives the trajectory and the grid; the RGB-D keyframes, placed on that trajectory, give
# the point cloud and the semantic markers.
#
#   log -> match -> loopclose -> optimize -> rasterize (laser.mk: SE(2) graph, grid, trajectory)
#   log -> extract (RGB-D keyframes, node clouds)
#   rasterize/trajectory.tum + extract -> cloudfuse: every keyframe at the optimised base pose
#     interpolated at its stamp (SE(2) lifted to SE(3), z up) x base_from_camera of the log, so
#     cloud.pcd / octomap.bt / octomap.ot are in the grid's map frame
#   -> label (semantic.mk) along the same trajectory, on the same grid
# Options: those of laser.mk and semantic.mk, EXTRACT_OPTS, CLOUDFUSE_OPTS.
include pipelines/laser.mk

OPTS_extract := $(EXTRACT_OPTS)
OPTS_cloudfuse := $(CLOUDFUSE_OPTS)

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

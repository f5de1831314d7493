# The full pipeline (laser + RGB-D + odometry, as on the paper's wheelchair): the laser graph
# SLAM gives the trajectory and the grid; the RGB-D keyframes, placed on that trajectory, give
# the point cloud and the semantic markers.
include pipelines/laser.mk

LABEL_TRAJECTORY := $(W)/rasterize
LABEL_GRID := $(W)/rasterize
include pipelines/semantic.mk

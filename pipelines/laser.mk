# The laser pipeline: [import ->] match -> loopclose -> optimize -> rasterize.
#
# Included by pipelines/run.mk (which defines LOG, W = $(OUT)/work, the import rule and the
# $(W)/<stage>.opts rule), or run alone on a CARMEN log or a strata log folder:
#   make -f pipelines/laser.mk DATA=../shared/data/carmen/mit-csail/mit-csail.clf OUT=out BIN=build/bin
# Every rule's prerequisites are the upstream manifests, the stage's binary and a file holding
# its options (rewritten only when they change), so a second run with nothing changed does
# nothing and a changed option re-runs that stage and what follows.
# Options: LASER_IMPORT_OPTS (standalone only), LASER_MATCH_OPTS, LASER_LOOPCLOSE_OPTS,
# LASER_OPTIMIZE_OPTS, LASER_RASTERIZE_OPTS.
ifeq ($(firstword $(MAKEFILE_LIST)),pipelines/laser.mk)
# ---- standalone: the log and the options files ---------------------------------------------
SHELL := bash
.SHELLFLAGS := -eu -o pipefail -c
.DELETE_ON_ERROR:
MAKEFLAGS += --no-builtin-rules
OUT ?= out
BIN ?= build/bin
W := $(OUT)/work
.DEFAULT_GOAL := laser
ifneq ($(wildcard $(DATA)/manifest.json),)
LOG := $(DATA)
else
LOG := $(W)/log
OPTS_import := $(LASER_IMPORT_OPTS)
$(LOG)/manifest.json: $(DATA) $(BIN)/strata-import $(W)/import.opts
	$(BIN)/strata-import carmen $(DATA) $(OPTS_import) --out $(LOG)
endif
.PHONY: FORCE
$(W)/%.opts: FORCE
	@mkdir -p $(@D); echo '$(OPTS_$*)' | cmp -s - $@ || echo '$(OPTS_$*)' > $@
FORCE:
endif

ifneq ($(LOG),)
OPTS_match := $(LASER_MATCH_OPTS)
OPTS_loopclose := $(LASER_LOOPCLOSE_OPTS)
OPTS_optimize := $(LASER_OPTIMIZE_OPTS)
OPTS_rasterize := $(LASER_RASTERIZE_OPTS)

$(W)/match/manifest.json: $(LOG)/manifest.json $(BIN)/strata-match $(W)/match.opts
	$(BIN)/strata-match $(LOG) --sensor laser $(OPTS_match) --out $(W)/match

$(W)/loopclose/manifest.json: $(W)/match/manifest.json $(LOG)/manifest.json \
                              $(BIN)/strata-loopclose $(W)/loopclose.opts
	$(BIN)/strata-loopclose $(W)/match $(LOG) --sensor laser $(OPTS_loopclose) --out $(W)/loopclose

# The graph optimize reads: loopclose's, or one a including pipeline sets before including this
# file (full.mk: the laser graph with the visual edges merged in).
OPTIMIZE_INPUT ?= $(W)/loopclose
$(W)/optimize/manifest.json: $(OPTIMIZE_INPUT)/manifest.json $(BIN)/strata-optimize \
                             $(W)/optimize.opts
	$(BIN)/strata-optimize $(OPTIMIZE_INPUT) $(OPTS_optimize) --out $(W)/optimize

$(W)/rasterize/manifest.json: $(W)/optimize/manifest.json $(LOG)/manifest.json \
                              $(BIN)/strata-rasterize $(W)/rasterize.opts
	$(BIN)/strata-rasterize $(W)/optimize $(LOG) $(OPTS_rasterize) --out $(W)/rasterize

BUNDLE_STAGES += $(W)/match $(W)/loopclose $(W)/optimize $(W)/rasterize

.PHONY: laser
laser: $(W)/rasterize/manifest.json
endif

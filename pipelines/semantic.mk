# Semantic markers (included by the pipelines that have RGB-D frames): the log's object database
# is compiled once (strata-label build-db), then strata-label finds the objects in the keyframes
# along the trajectory given in LABEL_TRAJECTORY (a stage folder holding trajectory.tum) and
# places them on the grid given in LABEL_GRID (a folder holding grid.yaml, optional).
# Options: LABEL_DB_OPTS, LABEL_OPTS.
OBJECT_DB := $(shell sed -n 's/.*"object_database": "\([^"]*\)".*/\1/p' $(LOG)/manifest.json 2>/dev/null)

ifneq ($(OBJECT_DB),)
OPTS_objectdb := $(LABEL_DB_OPTS)
OPTS_label := $(LABEL_OPTS)

$(W)/objectdb/manifest.json: $(LOG)/manifest.json $(BIN)/strata-label $(W)/objectdb.opts
	$(BIN)/strata-label build-db $(LOG)/$(OBJECT_DB) $(OPTS_objectdb) --out $(W)/objectdb

$(W)/label/manifest.json: $(LOG)/manifest.json $(LABEL_TRAJECTORY)/manifest.json \
                          $(W)/objectdb/manifest.json $(if $(LABEL_GRID),$(LABEL_GRID)/manifest.json) \
                          $(BIN)/strata-label $(W)/label.opts
	$(BIN)/strata-label $(LOG) $(LABEL_TRAJECTORY)/trajectory.tum --db $(W)/objectdb \
	  $(if $(LABEL_GRID),--grid $(LABEL_GRID)/grid.yaml) $(OPTS_label) --out $(W)/label

BUNDLE_STAGES += $(W)/label
endif

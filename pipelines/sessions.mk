# Several sessions of one building in one bundle (run by pipelines/map.mk when DATA holds more
# than one log, or BASE= names an existing bundle; not meant to be called by hand):
#
#   make map DATA="LOG_A LOG_B ..." OUT=DIR           every session from its log
#   make map DATA=LOG_C BASE=EXISTING_BUNDLE OUT=DIR  BASE's sessions reused, LOG_C added
#
# Layout: session 0's work is OUT/work (the single-session layout, so a one-session bundle is
# the first session of a bundle and BASE= takes it), session k's OUT/sessions/<k>/work; each is
# the unchanged per-log pipeline (pipelines/run.mk, target `session`) through its own optimize.
# Then the joint stages in OUT/joint:
#   align      strata-align --session LOG GRAPH ... (no initial guess; the first session's frame
#              is the map frame): the joint graph, node id session * 2^32 + local id
#   optimize   the joint graph with the single-session pipeline's back end and robust kernel
#   rasterize  every aligned session's scans into one grid; a trajectory per session
#   cloudfuse, objectdb, label (RGB-D logs): every aligned session's keyframes on its trajectory;
#              an object seen in several sessions is one marker
#   grids, changes  each aligned session's own grid on its joint trajectory, and strata-changes
#              over them: what changed between the sessions (with two aligned sessions or more)
# A session strata-align leaves unaligned is built as its own map, OUT/sessions/<k>/ (its own
# bundle: grid, cloud, markers), never mixed into the joint layers; the bundle's manifest lists
# every session and how it was aligned, or why not.
#
# BASE=: `strata-bundle reuse` checks every stage folder of BASE's sessions against its manifest
# (files and inputs by SHA-256; a mismatch stops with the file named) and links (or copies) them
# into OUT; only the new sessions' front ends run, then the joint stages.
#
# Phases (each a make of this file, so that the next one reads what the previous wrote):
#   plan    OUT/joint/sessions.mk: every session's log and folder (BASE's first)
#   fronts  the new sessions' front ends (in parallel under make -j)
#   check-sensors  every session has session 0's sensors
#   align   the joint graph; OUT/joint/aligned.mk: which sessions it holds
#   joint   the joint back end, the own maps of unaligned sessions, the bundle
# Options: ALIGN_OPTS, CHANGES_OPTS, JOINT_OPTIMIZE_OPTS (default: the single-session pipeline's
# optimize options), and those of the per-log pipelines (LASER_*_OPTS, CLOUDFUSE_OPTS,
# LABEL_OPTS, ...).
SHELL := bash
.SHELLFLAGS := -eu -o pipefail -c
.DELETE_ON_ERROR:
MAKEFLAGS += --no-builtin-rules

BASE ?=
PIPELINE ?= auto
ALIGN ?= $(BIN)/strata-align
J := $(OUT)/joint
SESSIONS_MK = $(MAKE) --no-print-directory -f pipelines/sessions.mk
RUN_SESSION = $(MAKE) --no-print-directory -f pipelines/run.mk BIN=$(BIN) WORLD=$(WORLD) SEED=$(SEED) \
              PIPELINE=
# Session k's folder (the OUT of its per-log pipeline).
session_out = $(if $(filter 0,$(1)),$(OUT),$(OUT)/sessions/$(1))

.PHONY: map plan fronts align joint FORCE
map:
	+@$(SESSIONS_MK) plan
	+@$(SESSIONS_MK) fronts
	+@$(SESSIONS_MK) check-sensors
	+@$(SESSIONS_MK) align
	+@$(SESSIONS_MK) joint

-include $(J)/sessions.mk
-include $(J)/aligned.mk

# ---- plan: the sessions -------------------------------------------------------------------------
# BASE's sessions keep their indices; each DATA log is the next one.
plan:
	+@[ -n "$(DATA)" ] || { echo "map: BASE=$(BASE) needs DATA=LOG, the session to add" >&2; exit 2; }
	+@mkdir -p $(J)
	+@{ k=0; \
	   if [ -n "$(BASE)" ]; then \
	     $(BIN)/strata-bundle reuse $(BASE) --out $(OUT) > $(J)/base.logs; \
	     while read -r log; do echo "SESSION_LOG_$$k := $$log"; k=$$((k + 1)); done < $(J)/base.logs; \
	   fi; \
	   for data in $(DATA); do \
	     if [ "$$k" = 0 ]; then out=$(OUT); else out=$(OUT)/sessions/$$k; fi; \
	     echo "SESSION_DATA_$$k := $$data"; \
	     echo "SESSION_LOG_$$k := $$($(RUN_SESSION) OUT=$$out DATA=$$data -s print-log)"; \
	     echo "NEW_SESSIONS += $$k"; k=$$((k + 1)); \
	   done; \
	   echo "SESSIONS := $$(seq -s ' ' 0 $$((k - 1)))"; \
	 } > $(J)/sessions.mk.tmp
	@mv $(J)/sessions.mk.tmp $(J)/sessions.mk

# ---- fronts: each new session's log and front end -------------------------------------------------
fronts: $(addprefix front-,$(NEW_SESSIONS))
front-%:
	+@$(RUN_SESSION) OUT=$(call session_out,$*) DATA=$(SESSION_DATA_$*) log
	+@pipeline=$(PIPELINE); \
	 if [ "$$pipeline" = auto ]; then \
	   pipeline=$$($(RUN_SESSION) OUT=$(call session_out,$*) DATA=$(SESSION_DATA_$*) -s print-pipeline); \
	 fi; \
	 case $$pipeline in laser|full) ;; *) echo "map: session $* ($(SESSION_DATA_$*)): the $$pipeline pipeline has no laser scans, and strata-align matches laser submaps" >&2; exit 1;; esac; \
	 echo "map: session $*: $(SESSION_LOG_$*) -> $(call session_out,$*)/work with the $$pipeline pipeline"; \
	 $(RUN_SESSION) OUT=$(call session_out,$*) DATA=$(SESSION_DATA_$*) PIPELINE=$$pipeline session

# The joint stages' pipeline: session 0's, and every session must have the same sensors.
ifneq ($(filter check-sensors align joint,$(MAKECMDGOALS)),)
PIPE := $(if $(filter auto,$(PIPELINE)),$(shell $(RUN_SESSION) OUT=$(OUT) DATA=$(SESSION_LOG_0) -s print-pipeline 2>/dev/null),$(PIPELINE))
endif
log_of = $(SESSION_LOG_$(1))
work_of = $(call session_out,$(1))/work

# Every session needs the sensors of session 0 (PIPELINE=auto): one bundle, one set of layers.
.PHONY: check-sensors
check-sensors:
ifeq ($(PIPELINE),auto)
	+@$(foreach k,$(SESSIONS),p=$$($(RUN_SESSION) OUT=$(OUT) DATA=$(call log_of,$(k)) -s print-pipeline); \
	  [ "$$p" = "$(PIPE)" ] || { echo "map: session $(k) ($(call log_of,$(k))) has the sensors of the $$p pipeline, session 0 those of the $(PIPE) one: one bundle needs the same sensors in every session (or PIPELINE=laser)" >&2; exit 1; };)
endif

# ---- align: the joint graph -------------------------------------------------------------------
OPTS_align := $(ALIGN_OPTS)
ALIGN_INPUTS := $(foreach k,$(SESSIONS),$(call log_of,$(k))/manifest.json $(call work_of,$(k))/optimize/manifest.json)
$(J)/align/manifest.json: $(ALIGN_INPUTS) $(ALIGN) $(J)/align.opts
	$(ALIGN) $(foreach k,$(SESSIONS),--session $(call log_of,$(k)) $(call work_of,$(k))/optimize) \
	  $(OPTS_align) --out $(J)/align

align: $(J)/align/manifest.json
	@echo "ALIGNED := $$($(BIN)/strata-bundle aligned $(J)/align)" > $(J)/aligned.mk.tmp
	@mv $(J)/aligned.mk.tmp $(J)/aligned.mk

# ---- joint: the back end over every aligned session ---------------------------------------------
UNALIGNED := $(filter-out $(ALIGNED),$(SESSIONS))
trajectory_of = $(J)/rasterize/$(if $(filter 0,$(1)),trajectory.tum,trajectory.session$(1).tum)

# The single-session pipeline's optimize options: full.mk's robust kernel over both sensors'
# loops (with the visual edges), laser.mk's otherwise.
ifeq ($(PIPE)$(VISUAL_EDGES),full)
LASER_OPTIMIZE_OPTS ?= --robust dcs
else ifeq ($(PIPE)$(VISUAL_EDGES),full1)
LASER_OPTIMIZE_OPTS ?= --robust dcs
endif
JOINT_OPTIMIZE_OPTS ?= $(LASER_OPTIMIZE_OPTS)
OPTS_optimize := $(JOINT_OPTIMIZE_OPTS)
OPTS_rasterize := $(LASER_RASTERIZE_OPTS)
OPTS_cloudfuse := $(CLOUDFUSE_OPTS)
OPTS_objectdb := $(LABEL_DB_OPTS)
OPTS_label := $(LABEL_OPTS)

$(J)/optimize/manifest.json: $(J)/align/manifest.json $(BIN)/strata-optimize $(J)/optimize.opts
	$(BIN)/strata-optimize $(J)/align $(OPTS_optimize) --out $(J)/optimize

$(J)/rasterize/manifest.json: $(J)/optimize/manifest.json $(BIN)/strata-rasterize $(J)/rasterize.opts \
                              $(foreach k,$(SESSIONS),$(call log_of,$(k))/manifest.json)
	$(BIN)/strata-rasterize $(J)/optimize $(foreach k,$(SESSIONS),$(call log_of,$(k))) \
	  $(OPTS_rasterize) --out $(J)/rasterize

JOINT_STAGES := $(J)/optimize $(J)/rasterize
ifeq ($(PIPE),full)
$(J)/cloudfuse/manifest.json: $(J)/rasterize/manifest.json $(BIN)/strata-cloudfuse $(J)/cloudfuse.opts \
                              $(foreach k,$(ALIGNED),$(call work_of,$(k))/extract/manifest.json)
	$(BIN)/strata-cloudfuse \
	  $(foreach k,$(ALIGNED),$(call trajectory_of,$(k)) $(call work_of,$(k))/extract) \
	  $(OPTS_cloudfuse) --out $(J)/cloudfuse
JOINT_STAGES += $(J)/cloudfuse

# The object database of session 0's log (one building, one set of objects).
OBJECT_DB := $(shell sed -n 's/.*"object_database": "\([^"]*\)".*/\1/p' $(call log_of,0)/manifest.json 2>/dev/null)
ifneq ($(OBJECT_DB),)
$(J)/objectdb/manifest.json: $(call log_of,0)/manifest.json $(BIN)/strata-label $(J)/objectdb.opts
	$(BIN)/strata-label build-db $(call log_of,0)/$(OBJECT_DB) $(OPTS_objectdb) --out $(J)/objectdb

$(J)/label/manifest.json: $(J)/rasterize/manifest.json $(J)/objectdb/manifest.json \
                          $(BIN)/strata-label $(J)/label.opts \
                          $(foreach k,$(ALIGNED),$(call log_of,$(k))/manifest.json)
	$(BIN)/strata-label $(foreach k,$(ALIGNED),$(call log_of,$(k)) $(call trajectory_of,$(k))) \
	  --db $(J)/objectdb --grid $(J)/rasterize/grid.yaml $(OPTS_label) --out $(J)/label
JOINT_STAGES += $(J)/label
endif
endif

# The change layer (stages/changes): each aligned session's scans alone on its joint trajectory,
# a grid per session in the map frame (rasterize aligns every grid to the resolution: one
# lattice), compared in session order by strata-changes.
ifneq ($(word 2,$(ALIGNED)),)
OPTS_changes := $(CHANGES_OPTS)
$(foreach k,$(ALIGNED),$(J)/grids/$(k)/manifest.json): $(J)/grids/%/manifest.json: \
    $(J)/rasterize/manifest.json $(BIN)/strata-rasterize $(J)/rasterize.opts
	$(BIN)/strata-rasterize $(call trajectory_of,$*) $(call log_of,$*) $(OPTS_rasterize) \
	  --out $(J)/grids/$*
$(J)/changes/manifest.json: $(foreach k,$(ALIGNED),$(J)/grids/$(k)/manifest.json) \
                            $(BIN)/strata-changes $(J)/changes.opts
	$(BIN)/strata-changes $(foreach k,$(ALIGNED),$(J)/grids/$(k)) $(OPTS_changes) --out $(J)/changes
JOINT_STAGES += $(J)/changes
endif

# An unaligned session: its own bundle from its own work (the per-log pipeline's bundle target;
# the file changes only when that make remade it).
$(foreach k,$(UNALIGNED),$(OUT)/sessions/$(k)/manifest.json): $(OUT)/sessions/%/manifest.json: FORCE
	+@$(RUN_SESSION) OUT=$(call session_out,$*) DATA=$(call log_of,$*) PIPELINE=$(PIPE) bundle

OPTS_bundle := $(BUNDLE_OPTS)
$(OUT)/manifest.json: $(addsuffix /manifest.json,$(JOINT_STAGES)) $(BIN)/strata-bundle \
                      $(J)/bundle.opts \
                      $(foreach k,$(UNALIGNED),$(call session_out,$(k))/manifest.json)
	$(BIN)/strata-bundle $(JOINT_STAGES) \
	  $(foreach k,$(SESSIONS),--session $(call log_of,$(k)) $(call work_of,$(k))) \
	  --align $(J)/align $(OPTS_bundle) --out $(OUT)

joint: $(OUT)/manifest.json

$(J)/%.opts: FORCE
	@mkdir -p $(@D); echo '$(OPTS_$*)' | cmp -s - $@ || echo '$(OPTS_$*)' > $@
FORCE:

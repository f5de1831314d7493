# `make map [DATA=…] [OUT=…] [PIPELINE=auto|laser|rgbd|full]` — included by the top Makefile.
#
# Two phases: first the log (simulated, imported or given), then the pipeline chosen from the
# sensors the log holds. Both run pipelines/run.mk, whose rules are keyed on the stages'
# manifests, so a second run with nothing changed does nothing.
OUT ?= out
DATA ?=
PIPELINE ?= auto
WORLD ?= examples/ward.json
SEED ?= 1

RUN_MK = $(MAKE) --no-print-directory -f pipelines/run.mk BIN=$(BIN) OUT=$(OUT) DATA=$(DATA) \
         WORLD=$(WORLD) SEED=$(SEED)

# `+`: these lines run make through $(RUN_MK), which GNU make does not see as $(MAKE), so without
# it the inner make gets no jobserver and `make -j2 map` ran every stage one at a time.
# MAP_BUILD= (empty) runs the pipeline with the tools already in BIN: a fleet's tasks
# (pipelines/fleet.mk) run many `make map` at once over one build. By default the tools this map
# runs are built (`tools`: MAP_TOOLS); `make test` builds the rest.
MAP_BUILD ?= tools
.PHONY: map
# Several sessions of one building (DATA="A B ...", or BASE=bundle to add DATA to it):
# pipelines/sessions.mk.
BASE ?=
# MAP_TOOLS: the tools the pipeline files name ($(BIN)/strata-NAME), so a stage added to a
# pipeline is built with it. One session: the log's tool (strata-sim for the simulated world,
# strata-import for a recording) and every stage of the laser, rgbd and full pipelines; several
# sessions add strata-align, strata-changes and both log tools.
tools_named_in = $(sort $(subst /,,$(shell grep -ho '/strata-[a-z][a-z]*' $(1))))
ifneq ($(BASE)$(word 2,$(DATA)),)
MAP_TOOLS = $(call tools_named_in,$(filter-out pipelines/fleet.mk pipelines/map.mk,$(wildcard pipelines/*.mk)))
else
MAP_TOOLS = $(filter-out $(if $(DATA),strata-sim,strata-import),\
  $(call tools_named_in,$(addprefix pipelines/,run.mk laser.mk rgbd.mk full.mk semantic.mk)))
endif
.PHONY: print-map-tools
print-map-tools:
	@echo $(MAP_TOOLS)
ifneq ($(BASE)$(word 2,$(DATA)),)
map: $(MAP_BUILD)
	+@$(MAKE) --no-print-directory -f pipelines/sessions.mk BIN=$(BIN) OUT=$(OUT) DATA="$(DATA)" \
	  BASE=$(BASE) PIPELINE=$(PIPELINE) WORLD=$(WORLD) SEED=$(SEED) map
	@echo "map: bundle of $(words $(DATA)) new and $(if $(BASE),$(BASE)'s,no earlier) sessions ready in $(OUT)/ (manifest.json: sessions; open $(OUT)/report.html, $(OUT)/map.glb)"
else
map: $(MAP_BUILD)
	+@$(RUN_MK) log
	+@log=$$($(RUN_MK) -s print-log); \
	 pipeline=$(PIPELINE); \
	 if [ "$$pipeline" = auto ]; then pipeline=$$($(RUN_MK) -s print-pipeline); fi; \
	 echo "map: $$log -> $(OUT) with the $$pipeline pipeline"; \
	 $(RUN_MK) PIPELINE=$$pipeline bundle
	@sed -n 's/^ *"pose_graph_certificate": "\(.*\)",\{0,1\}$$/map: pose graph \1/p' $(OUT)/manifest.json
	@echo "map: bundle ready in $(OUT)/ (open $(OUT)/report.html, $(OUT)/map.glb)"
endif

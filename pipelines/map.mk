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
# (pipelines/fleet.mk) run many `make map` at once over one build. By default only the strata-*
# tools are built (`tools`); `make test` builds the rest.
MAP_BUILD ?= tools
.PHONY: map
# Several sessions of one building (DATA="A B ...", or BASE=bundle to add DATA to it):
# pipelines/sessions.mk.
BASE ?=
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

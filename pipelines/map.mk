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
map: $(MAP_BUILD)
	+@$(RUN_MK) log
	+@log=$$($(RUN_MK) -s print-log); \
	 pipeline=$(PIPELINE); \
	 if [ "$$pipeline" = auto ]; then \
	   laser=$$(grep -c '"laser": true' "$$log/manifest.json" || true); \
	   rgbd=$$(grep -c '"rgbd": true' "$$log/manifest.json" || true); \
	   if [ "$$laser" -gt 0 ] && [ "$$rgbd" -gt 0 ]; then pipeline=full; \
	   elif [ "$$laser" -gt 0 ]; then pipeline=laser; \
	   elif [ "$$rgbd" -gt 0 ]; then pipeline=rgbd; \
	   else echo "map: $$log/manifest.json has neither laser nor RGB-D data" >&2; exit 1; fi; \
	 fi; \
	 echo "map: $$log -> $(OUT) with the $$pipeline pipeline"; \
	 $(RUN_MK) PIPELINE=$$pipeline bundle
	@sed -n 's/^ *"pose_graph_certificate": "\(.*\)",\{0,1\}$$/map: pose graph \1/p' $(OUT)/manifest.json
	@echo "map: bundle ready in $(OUT)/ (open $(OUT)/report.html, $(OUT)/map.glb)"

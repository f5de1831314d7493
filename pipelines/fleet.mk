# `make fleet FLEET=fleet.tsv OUT=DIR [ENGINE=local|slurm] [PARTITION=…] [RETRY=failed]` and
# `make fleet-status FLEET=… OUT=…` — included by the top Makefile. The fleet file and what a run
# writes: formats/fleet/README.md. Each row is one unchanged `make map` (pipelines/map.mk) into
# OUT/<building>/<name>/, run by `strata-fleet run-row`; once a building's rows have ended, its
# mapped logs are merged into one multi-session bundle, OUT/<building>/merged/ (`strata-fleet
# merge`: `make map DATA="LOG_1 LOG_2 ..."`, the failed rows listed in its manifest):
# - ENGINE=local (default): `make -k -j$(JOBS)` over the rows to run, no daemon needed;
# - ENGINE=slurm: one job array per building and one merge job after it (afterany), submitted
#   with sbatch (FLEET_WAIT=S waits up to S seconds for the jobs to end).
# A row whose bundle is current (its stamp has the row's key) is skipped; a row that failed with
# the same inputs is skipped unless RETRY=failed.
FLEET ?=
ENGINE ?= local
PARTITION ?=
RETRY ?=
FLEET_WAIT ?= 0
FLEET_TOOL = $(BIN)/strata-fleet
FLEET_ARGS = $(FLEET) --out $(OUT) --repo $(CURDIR) --bin $(BIN)

.PHONY: fleet fleet-status fleet-check
fleet-check:
	@[ -n "$(FLEET)" ] || { echo "fleet: FLEET=path/to/fleet.tsv is required" >&2; exit 2; }
	@case "$(ENGINE)" in local|slurm) ;; \
	  *) echo "fleet: ENGINE=$(ENGINE): expected local or slurm" >&2; exit 2;; esac

fleet: fleet-check build
ifeq ($(ENGINE),slurm)
	$(FLEET_TOOL) submit $(FLEET_ARGS) $(if $(RETRY),--retry $(RETRY)) \
	  $(if $(PARTITION),--partition $(PARTITION)) $(if $(filter-out 0,$(FLEET_WAIT)),--wait $(FLEET_WAIT))
else
	$(FLEET_TOOL) plan $(FLEET_ARGS) $(if $(RETRY),--retry $(RETRY)) --makefile $(OUT)/.fleet/rows.mk
	+@$(MAKE) --no-print-directory -k -f $(OUT)/.fleet/rows.mk -j$(JOBS) all || true
	+@$(MAKE) --no-print-directory -k -f $(OUT)/.fleet/rows.mk -j$(JOBS) merges || true
	@$(FLEET_TOOL) status $(FLEET_ARGS)
endif

fleet-status: fleet-check
	@$(FLEET_TOOL) status $(FLEET_ARGS)

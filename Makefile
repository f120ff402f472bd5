# The two commands of the README:
#   make run    the main job: the duct scene's reduced study, its outputs and figures in out/duct
#   make test   the tests
# Both install what is missing (Debian packages), build, then run.
PY      := /usr/bin/python3
BUILD   := $(CURDIR)/build
TRIBO   := $(BUILD)/bin/liggghts-tribo
export TRIBO_LIGGGHTS := $(TRIBO)
export PYTHONPATH := $(CURDIR)/postproc$(if $(PYTHONPATH),:$(PYTHONPATH))

.PHONY: all setup build run run-box run-turbulence run-bidisperse run-disperser run-disperser-standin run-disperser-held test bench bench-setup clean

all: build

setup build:
	@./setup.sh

run: setup
	@inputs/duct/scenes.sh $(CURDIR)/out/duct reduced

run-box: setup
	@inputs/box-flow/run.sh $(CURDIR)/out/box-flow

# the turbulence scene's reduced default (docs/turbulence-scene.md), outputs in out/turbulence-reduced
run-turbulence: setup
	@$(PY) inputs/turbulence/run.py --profile reduced --out $(CURDIR)/out/turbulence-reduced

# the bidisperse scene's reduced study (docs/bidisperse-scene.md): Table 2's three cases, DEM only
run-bidisperse: setup
	@nice -n 10 $(PY) inputs/bidisperse/run.py $(CURDIR)/out/bidisperse

# the disperser scene's reduced study (docs/disperser-scene.md) on the device's pulse: 2 ms of the
# compressible gas on the all-holes mesh (the capsule at 0.275 mm, PISO at steps of 1 us), held to 20 ms,
# the five cases replayed one-way; figures in out/disperser/figures
run-disperser: setup
	@$(PY) inputs/disperser/scene.py study $(CURDIR)/out/disperser --gas held

# the same five cases on the analytic stand-in gas (no gas solve), figures in out/disperser-standin/figures
run-disperser-standin: setup
	@$(PY) inputs/disperser/scene.py study $(CURDIR)/out/disperser-standin

# the name of run-disperser in sessions 13 and 14
run-disperser-held: run-disperser

test: setup
	@$(PY) -m pytest -q tests $(PYTEST_ARGS)

# what the benchmarks need beyond setup (the peer LAMMPS); a missing piece stops the bench
bench-setup: setup
	@bench/setup.sh

bench: bench-setup
	@for w in condenser area log; do $(PY) bench/overhead.py $$w || exit 1; done
	@g++ -O2 -std=c++17 -Iliggghts-plugin/src -o $(BUILD)/bench_plate_green bench/bench_plate_green.cpp && $(BUILD)/bench_plate_green 3000
	@$(PY) bench/electro_accuracy.py --out $(CURDIR)/out/bench
	@$(PY) bench/electro_scaling.py --quick --out $(CURDIR)/out/bench
	@$(PY) bench/ewald_accuracy.py --out $(CURDIR)/out/bench
	@$(PY) bench/charging_timestep.py --out $(CURDIR)/out/bench
	@$(PY) bench/contact_timestep.py --out $(CURDIR)/out/bench
	@$(PY) bench/jkr_timestep.py --out $(CURDIR)/out/bench
	@$(PY) bench/coupling_bench.py
	@$(PY) bench/coupling_interval.py --out $(CURDIR)/out/bench
	@$(PY) bench/hit_effects.py
	@$(PY) bench/coupling_paths.py --quick --out $(CURDIR)/out/bench
	@$(PY) bench/coupling_cost_model.py --out $(CURDIR)/out/bench
	@$(PY) bench/coupling_overhead.py --csv $(CURDIR)/out/bench/coupling-overhead.csv
	@$(PY) bench/replay_accuracy.py --out $(CURDIR)/out/bench

clean:
	rm -rf build out

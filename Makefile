# The two commands of the README:
#   make run    the main job (default scene and its outputs in out/)
#   make test   the tests
# Both install what is missing (Debian packages), build, then run.
PY      := /usr/bin/python3
BUILD   := $(CURDIR)/build
TRIBO   := $(BUILD)/bin/liggghts-tribo
export TRIBO_LIGGGHTS := $(TRIBO)
export PYTHONPATH := $(CURDIR)/postproc$(if $(PYTHONPATH),:$(PYTHONPATH))

.PHONY: all setup build run test bench clean

all: build

setup build:
	@./setup.sh

run: setup
	@inputs/box-flow/run.sh $(CURDIR)/out/box-flow

test: setup
	@$(PY) -m pytest -q tests $(PYTEST_ARGS)

bench: setup
	@for w in condenser area log; do $(PY) bench/overhead.py $$w; done

clean:
	rm -rf build out

# The workspace's commands. `make demo` runs the main job, `make test` the whole test suite.
SHELL := /bin/bash
ROOT  := $(CURDIR)
PY    := $(ROOT)/.venv/bin/python
RUN   := source $(ROOT)/devel/setup.bash &&
STAGE ?= 1
ALGO  ?= d3qn
SEED  ?= 0
EPISODES ?= 3000
PRESET ?= stage_$(STAGE)
SAVE_DIR ?= training/$(PRESET)_$(ALGO)_s$(SEED)

NAME  ?= seed001_optimisers
SPEC  ?= src/tb3_studies/sweeps/tiny.yaml

.PHONY: setup build lint test test-fast demo bench train experiment sweep clean help

help:
	@echo "make setup | build | lint | test [PYTEST_ARGS=...] | test-fast | demo | bench | train STAGE=1 ALGO=d3qn SEED=0 [PRESET=... EPISODES=3000 SAVE_DIR=... TRAIN_ARGS=...] | experiment NAME=seed001_optimisers [EXPERIMENT_ARGS=--smoke] | sweep SPEC=src/tb3_studies/sweeps/tiny.yaml [SWEEP_ARGS=\"--smoke | --jobs 2 | --address HOST:PORT\"] | clean"

setup:
	@bash tools/setup.sh

# build/.fresh: the setup and the catkin build are redone only when one of their inputs changed (or the venv or
# devel/ is gone), so that `make train`, `make demo` and the rest start at once; `make setup` always checks.
BUILD_INPUTS := Makefile tools/setup.sh tools/apt-packages.txt requirements.txt CMakeLists.txt \
  $(wildcard src/*/CMakeLists.txt src/*/package.xml src/*/setup.py src/*/msg/*.msg src/*/srv/*.srv)

build:
	@if [ ! -x .venv/bin/python ] || [ ! -f devel/setup.bash ]; then rm -f build/.fresh; fi
	@$(MAKE) --no-print-directory -s build/.fresh

build/.fresh: $(BUILD_INPUTS)
	@bash tools/setup.sh
	@mkdir -p build && touch build/CATKIN_IGNORE
	@if [ ! -f build/Makefile ]; then \
	  cmake -S . -B build -DCATKIN_DEVEL_PREFIX=$(ROOT)/devel -DPYTHON_EXECUTABLE=$(PY) \
	    -DCATKIN_ENABLE_TESTING=OFF > build/cmake.log 2>&1 || { cat build/cmake.log; echo "make build: cmake failed (log above)"; exit 1; }; fi
	@$(MAKE) --no-print-directory -s -C build > build/make.log 2>&1 || { cat build/make.log; echo "make build: catkin build failed (log above)"; exit 1; }
	@test -f devel/setup.bash
	@touch $@

# Tests run on TEST_WORKERS xdist workers (the cores, at most 4; PYTEST_ARGS="-n 0" runs them in one process); loadgroup keeps each module's shared fixtures (one
# simulator, one finished training) on one worker (tests/kinds.py). The kinds: markers unit / ros / gui / slow.
# --max-worker-restart=0: a worker that crashes (a segfault) ends the run with that test named, instead of a replaced
# worker and a suite that stood still at 99 % (seen beside a CPU hog, docs/data-safety.md).
TEST_WORKERS ?= $(shell n=$$(nproc 2>/dev/null || echo 1); echo $$(( n > 4 ? 4 : n )))
TEST_XDIST   := -n $(TEST_WORKERS) --dist loadgroup --no-loadscope-reorder --max-worker-restart=0

# style and types of src/ (pyproject.toml: ruff, line length 120; mypy); make test runs it first
lint: build
	@$(ROOT)/.venv/bin/ruff check src || { echo "make lint: ruff found the problems above"; exit 1; }
	@$(RUN) $(ROOT)/.venv/bin/mypy || { echo "make lint: mypy found the problems above"; exit 1; }

# the whole suite (what CI runs); its last line: make test: N passed, ... in S s wall on W workers
test: lint
	@rm -f build/test-summary.txt; $(RUN) TB3_SUITE_SUMMARY=$(ROOT)/build/test-summary.txt $(PY) -m pytest tests $(TEST_XDIST) \
	  --durations=25 $(PYTEST_ARGS); rc=$$?; \
	  echo "make test: $$(cat build/test-summary.txt 2>/dev/null || echo 'no summary') (exit $$rc)"; exit $$rc

# the developer's loop: no rosmaster and nothing slow (tests/durations.txt), in parallel
test-fast: build
	@rm -f build/test-summary.txt; $(RUN) TB3_SUITE_SUMMARY=$(ROOT)/build/test-summary.txt $(PY) -m pytest tests $(TEST_XDIST) \
	  -m "not ros and not slow" -q --durations=10 $(PYTEST_ARGS); rc=$$?; \
	  echo "make test-fast: $$(cat build/test-summary.txt 2>/dev/null || echo 'no summary') (exit $$rc)"; exit $$rc

demo: build
	@$(RUN) $(PY) tools/demo.py $(DEMO_ARGS)

bench: build
	@$(RUN) $(PY) bench/run_all.py

train: build
	@$(RUN) $(PY) -m turtlebot3_dqn.train --preset $(PRESET) --algo $(ALGO) --seed $(SEED) --episodes $(EPISODES) --save-dir $(SAVE_DIR) $(TRAIN_ARGS)

experiment: build
	@$(RUN) $(PY) -m tb3_studies.experiment $(NAME) $(EXPERIMENT_ARGS)

sweep: build
	@$(RUN) $(PY) -m tb3_studies.sweep $(SPEC) $(SWEEP_ARGS)

clean:
	rm -rf build devel

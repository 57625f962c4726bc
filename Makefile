# csgbench: `make bench` and `make test` set everything up on first use and skip what is done.
SHELL := /bin/bash
VENV ?= .venv
PY := $(VENV)/bin/python
PIP := $(PY) -m pip
STAMPS := .stamps
# The folder of real models (others' files, never committed); a case whose model is missing is skipped.
CSGBENCH_MODELS ?= $(abspath ../shared/models)
export CSGBENCH_MODELS
FULL ?=
JOBS ?= 1
RESULTS ?= results/bench.jsonl
IDENTITIES ?= results/identities.jsonl

APT_BUILD := g++ cmake libcgal-dev libgmp-dev libmpfr-dev libboost-dev libeigen3-dev libtbb-dev
# Only the tests need these: LaTeX to compile the report's tables, Chromium to load its page.
APT_TEST := texlive-latex-base texlive-latex-recommended chromium

.PHONY: all setup build bench bench-full table2 identities report microbench test test-py test-cpp clean distclean

all: bench

$(STAMPS):
	@mkdir -p $(STAMPS)

# Debian packages: install only the missing ones (apt-get update first, as the machine needs).
$(STAMPS)/apt-build: | $(STAMPS)
	@bash harness/setup/apt_install.sh $(APT_BUILD)
	@touch $@

$(STAMPS)/apt-test: | $(STAMPS)
	@bash harness/setup/apt_install.sh $(APT_TEST)
	@touch $@

$(STAMPS)/venv: | $(STAMPS)
	@test -x $(PY) || python3 -m venv $(VENV)
	@touch $@

# Python packages: csgbench itself in editable mode, with the baselines' libraries and the
# test tools. Redone only when pyproject.toml changes.
$(STAMPS)/deps: pyproject.toml $(STAMPS)/venv
	$(PIP) install -q --upgrade pip
	$(PIP) install -q "scikit-build-core>=0.10" "nanobind>=2.4" numpy
	$(PIP) install -q --no-build-isolation -e ".[baselines,test,dask]"
	@touch $@

# The C++ build (ncsg and the CGAL baselines): incremental CMake in build/main, modules written
# next to their Python packages. A no-op when nothing changed. The lock keeps two builds
# from sharing the folder at once.
build: $(STAMPS)/apt-build $(STAMPS)/deps
	@mkdir -p build
	@flock build/.lock bash -c 'cmake -S . -B build/main -DCMAKE_BUILD_TYPE=Release \
	  -DPython_EXECUTABLE=$(abspath $(PY)) > build/cmake-configure.log 2>&1 \
	  || { cat build/cmake-configure.log; exit 1; }; cmake --build build/main -j $$(nproc)'

setup: build

# The default benchmark: minutes on a 2-core laptop. FULL=1: the papers' scale.
bench: setup
	$(VENV)/bin/csgbench bench $(if $(FULL),--full) --jobs $(JOBS) --out $(RESULTS) --resume
	$(VENV)/bin/csgbench report $(RESULTS) $(wildcard $(IDENTITIES)) --out reports

bench-full:
	$(MAKE) bench FULL=1

# Barki Table 2: P ∩ P for every real model, each output checked against P exactly.
table2: setup
	$(VENV)/bin/csgbench bench --suite barki-table2 --jobs 1 --out $(RESULTS) --resume
	$(VENV)/bin/csgbench report $(RESULTS) $(wildcard $(IDENTITIES)) --out reports

identities: setup
	$(VENV)/bin/csgbench identities --count $(or $(COUNT),30) --seed $(or $(SEED),1) --evaluator all --jobs 2 --out $(IDENTITIES) --resume
	$(VENV)/bin/csgbench report $(wildcard $(RESULTS)) $(IDENTITIES) --out reports

report: setup
	$(VENV)/bin/csgbench report $(wildcard $(RESULTS) $(IDENTITIES)) --out reports

microbench: setup
	$(VENV)/bin/pytest -q benchmarks --benchmark-only --benchmark-autosave $(if $(COMPARE),--benchmark-compare)

test: setup $(STAMPS)/apt-test test-cpp test-py

test-cpp: setup
	ctest --test-dir build/main --output-on-failure

test-py: setup
	$(VENV)/bin/pytest -q -p no:cacheprovider tests

clean:
	rm -rf build
	find evaluator baselines -name '*.so' -delete

distclean: clean
	rm -rf $(VENV) $(STAMPS)

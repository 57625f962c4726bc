# csgbench: `make bench` and `make test` set everything up on first use and skip what is done.
SHELL := /bin/bash
VENV ?= .venv
PY := $(VENV)/bin/python
PIP := $(PY) -m pip
STAMPS := .stamps
# The folder of real models (others' files, never committed); a case whose model is missing is skipped.
CSGBENCH_MODELS ?= $(abspath ../shared/models)
export CSGBENCH_MODELS
# Others' CSG scenes (thingiCSG: QuickCSG's scenes, OpenSCAD programs); missing: those cases are skipped.
CSGBENCH_THINGICSG ?= $(abspath ../shared/thingicsg)
export CSGBENCH_THINGICSG
FULL ?=
# kigumi's headers (an unmodified upstream snapshot, read in place); empty: no kigumi baseline.
KIGUMI_DIR ?= $(abspath ../shared/third_party/kigumi)
# The lock file of every Python package `make` installs (exact versions and hashes).
LOCK := requirements.lock
LOCK_EXTRAS := build baselines test dask
# trueform (non-commercial licence) is an optional baseline outside the lock: TRUEFORM=1
# installs its extra, newest allowed release.
TRUEFORM ?=
LOCK_PYTHON := 3.11
LOCK_PLATFORM := x86_64-manylinux_2_36
UNPINNED ?=
UNPINNED_VENV := .venv-unpinned
# The environment the tests run in: the locked one, or with UNPINNED=1 the newest releases.
TEST_VENV := $(if $(UNPINNED),$(UNPINNED_VENV),$(VENV))
comma := ,
space := $(subst ,, )
JOBS ?= 1
RESULTS ?= results/bench.jsonl
IDENTITIES ?= results/identities.jsonl
PERF_RESULTS ?= results/perf.jsonl

APT_BUILD := g++ cmake libcgal-dev libgmp-dev libmpfr-dev libboost-dev libeigen3-dev libtbb-dev
# openscad: flattens .scad programs, renders the nodes our front end does not read, and is an evaluator.
APT_BUILD += openscad
# Only the tests need these: LaTeX to compile the report's tables, Chromium to load its page.
APT_TEST := texlive-latex-base texlive-latex-recommended chromium

.PHONY: all setup build bench bench-full perf table2 identities report compare microbench test lint-imports test-py test-cpp clean distclean lock unpinned-deps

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

# Python packages: exactly the versions (and hashes) of $(LOCK), then csgbench itself in
# editable mode. Redone only when the lock or pyproject.toml changes.
$(STAMPS)/deps: $(LOCK) pyproject.toml $(STAMPS)/venv
	$(PIP) install -q --require-hashes -r $(LOCK)
	$(PIP) install -q --no-build-isolation --no-deps -e .
	@touch $@

$(STAMPS)/trueform: pyproject.toml $(STAMPS)/deps
	$(PIP) install -q --no-build-isolation -e ".[trueform]"
	@touch $@

# The lock: pyproject.toml's ranges resolved to exact versions with hashes by uv, for the
# Python and platform of these machines. Rerun after changing a range, or to move forward.
lock: $(STAMPS)/venv
	$(PIP) install -q "uv>=0.5,<1"
	$(VENV)/bin/uv pip compile pyproject.toml $(foreach e,$(LOCK_EXTRAS),--extra $(e)) \
	  --python-version $(LOCK_PYTHON) --python-platform $(LOCK_PLATFORM) \
	  --generate-hashes --no-header -o $(LOCK)

# UNPINNED=1: the newest versions pyproject.toml allows, in their own environment (the C++
# modules are still built by the locked one), so a breaking release is found on purpose.
# Always re-resolved: there is no stamp, since "newest" changes without our files changing.
$(UNPINNED_VENV)/bin/python:
	python3 -m venv $(UNPINNED_VENV)

unpinned-deps: $(UNPINNED_VENV)/bin/python
	$(UNPINNED_VENV)/bin/python -m pip install -q --upgrade --upgrade-strategy eager \
	  -e ".[$(subst $(space),$(comma),$(LOCK_EXTRAS))]"
	@$(UNPINNED_VENV)/bin/python -m pip list 2>/dev/null | grep -iE '^(manifold3d|libigl|pymeshlab|meshlib|numpy|trimesh) '

# The C++ build (ncsg, the CGAL baselines and kigumi): incremental CMake in build/main, modules
# written next to their Python packages. A no-op when nothing changed. The lock keeps two
# builds from sharing the folder at once. kigumi is built when its headers are at KIGUMI_DIR
# (KIGUMI_DIR= skips it); its patched headers and private Boost 1.81 go to build/kigumi.
build: $(STAMPS)/apt-build $(STAMPS)/deps $(if $(TRUEFORM),$(STAMPS)/trueform)
	@mkdir -p build
	@flock build/.lock bash -c 'bash baselines/cgal/kigumi/prepare.sh "$(KIGUMI_DIR)" build/kigumi; \
	  cmake -S . -B build/main -DCMAKE_BUILD_TYPE=Release \
	  -DKIGUMI_PREPARED=$(abspath build/kigumi) \
	  -DPython_EXECUTABLE=$(abspath $(PY)) > build/cmake-configure.log 2>&1 \
	  || { cat build/cmake-configure.log; exit 1; }; cmake --build build/main -j $$(nproc)'

setup: build

# The default benchmark: minutes on a 2-core laptop. FULL=1: the papers' scale.
bench: setup
	$(VENV)/bin/csgbench bench $(if $(FULL),--full) --jobs $(JOBS) --out $(RESULTS) --resume
	$(VENV)/bin/csgbench report $(RESULTS) $(wildcard $(IDENTITIES)) --out reports

bench-full:
	$(MAKE) bench FULL=1

# Issue #16's performance suite: ncsg (all CPUs, and one thread as ncsg-1t) against manifold3d,
# median of 5, every scene kind of the issue; its own report in reports/perf/ ("Performance vs
# manifold3d": ratios end to end and compute only, memory, ring slope, targets met or missed).
perf: setup
	$(VENV)/bin/csgbench bench --suite perf --jobs 1 --out $(PERF_RESULTS) --resume
	$(VENV)/bin/csgbench report $(PERF_RESULTS) --out reports/perf

# Barki Table 2: P ∩ P for every real model, each output checked against P exactly.
table2: setup
	$(VENV)/bin/csgbench bench --suite barki-table2 --jobs 1 --out $(RESULTS) --resume
	$(VENV)/bin/csgbench report $(RESULTS) $(wildcard $(IDENTITIES)) --out reports

identities: setup
	$(VENV)/bin/csgbench identities --count $(or $(COUNT),30) --seed $(or $(SEED),1) --evaluator all --jobs 2 --out $(IDENTITIES) --resume
	$(VENV)/bin/csgbench report $(wildcard $(RESULTS)) $(IDENTITIES) --out reports

report: setup
	$(VENV)/bin/csgbench report $(wildcard $(RESULTS) $(IDENTITIES)) --out reports

# Two runs side by side: `make compare BASE=old.jsonl NEW=new.jsonl`, or one file holding two
# commits: `make compare BASE=results/bench.jsonl COMPARE_ARGS="--base-commit A --new-commit B"`.
# More options (--metric e2e, --fail-on-regression, --format md) go in COMPARE_ARGS.
compare: $(STAMPS)/deps
	$(if $(BASE),,$(error give BASE=results.jsonl and NEW=results.jsonl (see csgbench compare --help)))
	$(VENV)/bin/csgbench compare $(BASE) $(NEW) $(COMPARE_ARGS)

microbench: setup
	$(VENV)/bin/pytest -q benchmarks --benchmark-only --benchmark-autosave $(if $(COMPARE),--benchmark-compare)

test: setup $(STAMPS)/apt-test lint-imports test-cpp test-py

# The layering of the Python packages (pyproject.toml's [tool.importlinter] contracts).
lint-imports: setup
	$(TEST_VENV)/bin/lint-imports

test-cpp: setup
	ctest --test-dir build/main --output-on-failure

test-py: setup $(if $(UNPINNED),unpinned-deps)
	$(TEST_VENV)/bin/pytest -q -p no:cacheprovider tests

clean:
	rm -rf build
	find evaluator baselines -name '*.so' -delete

distclean: clean
	rm -rf $(VENV) $(UNPINNED_VENV) $(STAMPS)

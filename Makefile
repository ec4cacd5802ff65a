# Two commands for a newcomer: `make demo` (the main job) and `make test` (the whole suite).
# Each sets itself up the first time (venv, pinned wheels, colcon build, the numba kernels compiled) and
# skips that when done.
SHELL := /bin/bash
PYTHON ?= python3
VENV := .venv
STAMP_VENV := $(VENV)/.requirements.stamp
STAMP_BUILD := install/.build.stamp
PKGS := cdpr_msgs tf2_msgs cdpr_model cdpr_ros cdpr_feedforward cdpr_controller cdpr_sim cdpr_bringup_scripts
SOURCES := $(shell find $(PKGS) -type f -not -path '*/__pycache__/*' -not -name '*.pyc' 2>/dev/null)
ENV := source env.sh &&

.PHONY: all venv build lint docs test demo bench clean distclean

all: build

$(STAMP_VENV): requirements.txt tools/fix_ros_wheel_cmake.py
	test -x $(VENV)/bin/python || $(PYTHON) -m venv $(VENV)
	$(VENV)/bin/python -m pip install --quiet --upgrade pip
	$(VENV)/bin/python -m pip install --quiet -r requirements.txt
	$(VENV)/bin/python tools/fix_ros_wheel_cmake.py
	touch $@

venv: $(STAMP_VENV)

$(STAMP_BUILD): $(STAMP_VENV) $(SOURCES)
	source $(VENV)/bin/activate && \
	  prefix="$$(python -c 'import sys; print(sys.prefix)')" && \
	  export AMENT_PREFIX_PATH="$$prefix" CMAKE_PREFIX_PATH="$$prefix" && \
	  colcon --log-base build/log build --base-paths $(PKGS) --event-handlers console_cohesion- \
	    --cmake-args -DPython3_EXECUTABLE="$$(which python)" -DBUILD_TESTING=OFF -Wno-dev
	$(ENV) python -m cdpr_model.study.warm
	touch $@

build: $(STAMP_BUILD)

# ruff (style, imports, docstrings, bugbear, pyupgrade) and mypy (strict for cdpr_model), both set in pyproject.toml
lint: build
	$(ENV) ruff check . && mypy

# docs/parameters.md from the nodes' parameter declarations (tests/test_parameters.py checks it is current)
docs: build
	$(ENV) python -m cdpr_bringup_scripts.parameters docs/parameters.md

# pytest in three sessions (tools/run_tests.sh): the wall_clock tests alone at normal priority with, beside
# them at nice 10, the tests that start no ROS; then the other ROS process tests. ARGS go to each session.
test: lint
	$(ENV) bash tools/run_tests.sh $(ARGS)

demo: build
	$(ENV) cdpr-demo && cdpr-identify demo

bench: build
	$(ENV) for b in benchmarks/*.py; do python "$$b" || exit 1; done

clean:
	rm -rf build install log

distclean: clean
	rm -rf $(VENV)

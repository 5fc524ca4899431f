# Set-up and entry points. Everything runs inside .venv, created on first use from the
# pinned requirements.txt. The package is installed in develop mode with the venv as its
# ament prefix, laid out as colcon would: executables in .venv/lib/isle_academy_ros/
# (where `ros2 run` looks; also linked into .venv/bin as console scripts), share/ files
# (config, urdf, launch, sounds) linked from this checkout so edits take effect at once.

SHELL := /bin/bash
PYTHON ?= python3
VENV := $(CURDIR)/.venv
VPY := $(VENV)/bin/python
STAMP := $(VENV)/.isle_academy_installed
SHARE := $(VENV)/share/isle_academy_ros

export AMENT_PREFIX_PATH := $(VENV)$(if $(AMENT_PREFIX_PATH),:$(AMENT_PREFIX_PATH))
export ROS_AUTOMATIC_DISCOVERY_RANGE ?= LOCALHOST
export PYTHONUNBUFFERED := 1

.PHONY: venv demo check test study bench profile clean system-deps portal console console-web chromium

# The web console's page: npm packages pinned by package-lock.json (npm ci), bundled by
# esbuild into $(WEB)/dist (served by the bridge; nothing comes from a CDN at run time).
WEB := $(CURDIR)/isle_academy_ros/console/web
WEB_STAMP := $(WEB)/node_modules/.isle_installed
WEB_SOURCES := $(wildcard $(WEB)/src/*.js) $(WEB)/console.css $(WEB)/build.mjs

venv: $(STAMP)

$(STAMP): requirements.txt setup.py setup.cfg package.xml isle_academy_ros/executables.py
	test -x $(VPY) || $(PYTHON) -m venv $(VENV)
	$(VPY) -m pip install --quiet --disable-pip-version-check -r requirements.txt
	$(VPY) -m pip install --quiet --disable-pip-version-check --no-deps --no-build-isolation -e .
	mkdir -p $(VENV)/share/ament_index/resource_index/packages $(SHARE)
	ln -sfn $(CURDIR)/resource/isle_academy_ros $(VENV)/share/ament_index/resource_index/packages/isle_academy_ros
	for item in package.xml config urdf launch sounds; do ln -sfn $(CURDIR)/$$item $(SHARE)/$$item; done
	for exe in $(VENV)/lib/isle_academy_ros/*; do ln -sfn $$exe $(VENV)/bin/$$(basename $$exe); done
	touch $(STAMP)

$(WEB_STAMP): $(WEB)/package.json $(WEB)/package-lock.json
	cd $(WEB) && npm ci --no-audit --no-fund
	touch $(WEB_STAMP)

$(WEB)/dist/app.js: $(WEB_STAMP) $(WEB_SOURCES)
	cd $(WEB) && node build.mjs

console-web: $(WEB)/dist/app.js

# Debian's Chromium for the browser tests (an alias: system-deps installs it).
chromium: system-deps

# A person trains at the web console: the graph without the emulated trainee, plus the
# bridge; open the printed URL (it carries this run's access token).
# CONSOLE_ARGS=--tracked-feet: the pedals from VR foot trackers (docs/console.md).
console: venv console-web
	$(VENV)/bin/bringup --console --timeout-s 86400 $(CONSOLE_ARGS)

demo: venv console-web
	$(VENV)/bin/bringup --watch

# The fast inner loop: the cores' unit tests, no node process, no DDS (about a minute).
check: venv
	$(VPY) -m pytest -m "not graph and not slow"

# The whole suite (what .ci/run calls): unit, graph, browser and system tests; the Debian
# packages it needs (tools/install-system-deps.sh: chromium, postgresql, openssl, iproute2)
# are installed first when missing (as root).
test: venv console-web system-deps
	$(VPY) -m pytest -m "not study"

# The paper's cohort study in full (its five exercises, about 35 min on two cores), left out
# of make test, which runs it on one exercise.
study: venv
	$(VPY) -m pytest -m study

# Debian packages of the browser, store, HTTPS and two-host tests, installed only when missing.
system-deps:
	tools/install-system-deps.sh

portal: venv
	$(VENV)/bin/portal

bench: venv
	$(VPY) bench/bench.py

# Where each node of the demo graph spends its time: py-spy on every node at once
# (bench/results/profile/summary.txt; as root).
profile: venv
	$(VPY) bench/profile_graph.py

clean:
	rm -rf $(VENV) build install log .pytest_cache

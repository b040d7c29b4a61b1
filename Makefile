# Set-up-free entry points: `make demo` runs the main job on the default case, `make test` the tests.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
APT_PACKAGES := openfoam liggghts libliggghts3 chromium

.PHONY: setup demo test clean compile-cache

setup: $(STAMP) system-packages compile-cache

$(STAMP): pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet -e '.[test]'
	touch $(STAMP)

# OpenFOAM, LIGGGHTS and Chromium (the report's browser test) come from Debian; install them only when missing.
system-packages:
	@missing=""; \
	for p in $(APT_PACKAGES); do dpkg -s $$p >/dev/null 2>&1 || missing="$$missing $$p"; done; \
	if [ -n "$$missing" ]; then \
	  echo "installing Debian packages:$$missing"; \
	  SUDO=$$( [ "$$(id -u)" = 0 ] || echo sudo ); \
	  $$SUDO apt-get update -qq && DEBIAN_FRONTEND=noninteractive $$SUDO apt-get install -y -qq $$missing >/dev/null; \
	fi

# the programs of the catalogue's cases compiled once per code version (a first run then loads them)
compile-cache: $(STAMP)
	$(BIN)/python -m scripts.warm_cache

# the whole Run-4 workflow: flow, model ensemble, comparisons; results/lee_hsu_run4/report.html; ends with the verdict
demo: setup
	$(BIN)/saltation run cases/lee_hsu_run4

# One pytest worker per core (pytest-xdist), each test file on one worker so that its
# module fixtures (an OpenFOAM run, a settled DEM bed, a compiled program) are made once.
test: setup
	$(BIN)/python -m pytest -q -n auto --dist loadfile

clean:
	rm -rf results .pytest_cache

# Two entry points for a fresh machine: `make demo` and `make test`.
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
SUDO := $(if $(filter 0,$(shell id -u)),,sudo)

.PHONY: setup engines liggghts-fix demo test

$(STAMP): pyproject.toml
	$(PY) -m venv $(VENV)
	$(BIN)/pip install -q --upgrade pip
	$(BIN)/pip install -q -e '.[test]'
	touch $(STAMP)

setup: $(STAMP)

# What the tests run besides the package (Debian packages): the real engines, LIGGGHTS'
# headers and library with MPI's (the fluid fix is built against them), and the browser
# (with its driver) the report is opened in.
DEBIAN := yade liggghts libliggghts-dev libopenmpi-dev chromium chromium-driver
engines:
	@if ! dpkg -s $(DEBIAN) >/dev/null 2>&1; then \
	  $(SUDO) apt-get update -qq && \
	  DEBIAN_FRONTEND=noninteractive $(SUDO) apt-get install -y -qq $(DEBIAN); \
	fi

# bedload-liggghts: LIGGGHTS with the compiled fluid fix (into bedload's cache folder)
liggghts-fix: setup engines
	$(BIN)/python -m bedload.engines.fluidfix

demo: setup
	$(BIN)/bedload demo --out demo

test: setup engines liggghts-fix
	$(BIN)/bedload warmup
	$(BIN)/pytest -q -rs

# Two entry points for a fresh machine: `make demo` and `make test`.
PY ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed
SUDO := $(if $(filter 0,$(shell id -u)),,sudo)

.PHONY: setup engines demo test

$(STAMP): pyproject.toml
	$(PY) -m venv $(VENV)
	$(BIN)/pip install -q --upgrade pip
	$(BIN)/pip install -q -e '.[test]'
	touch $(STAMP)

setup: $(STAMP)

# What the tests run besides the package (Debian packages): the real engines, and the
# browser (with its driver) the report is opened in.
DEBIAN := yade liggghts chromium chromium-driver
engines:
	@if ! dpkg -s $(DEBIAN) >/dev/null 2>&1; then \
	  $(SUDO) apt-get update -qq && \
	  DEBIAN_FRONTEND=noninteractive $(SUDO) apt-get install -y -qq $(DEBIAN); \
	fi

demo: setup
	$(BIN)/bedload demo --out demo

test: setup engines
	$(BIN)/bedload warmup
	$(BIN)/pytest -q

# Setup and the two README commands. Every target installs what it needs itself.
PYTHON ?= python3.11
VENV   ?= .venv
PY     := $(VENV)/bin/python
PIP    := $(PY) -m pip
STAMP  := $(VENV)/.installed
DEMO_OUT ?= runs/demo
DEMO_METHOD ?= geo+scorer

.PHONY: setup demo test clean-venv

setup: $(STAMP)

$(STAMP): pyproject.toml
	@# open3d links libusb-1.0 at import time; install it via apt when missing.
	@if ! ldconfig -p 2>/dev/null | grep -q 'libusb-1.0.so.0'; then \
	  echo "installing libusb-1.0-0 (needed by open3d)"; \
	  SUDO=$$( [ "$$(id -u)" = 0 ] || echo sudo ); \
	  $$SUDO apt-get update -qq && $$SUDO apt-get install -y -qq libusb-1.0-0; \
	fi
	@test -x $(PY) || $(PYTHON) -m venv $(VENV) || python3 -m venv $(VENV)
	$(PIP) install -q --upgrade pip
	@# torch first and pinned: this takes the local CPU wheel; an unpinned torch pulls a multi-GB CUDA build.
	$(PIP) install -q torch==2.13.0
	$(PIP) install -q -e '.[dev]'
	@touch $(STAMP)

demo: setup
	$(VENV)/bin/gopi-geo place gopi_geo/data/example_case --method $(DEMO_METHOD) --out $(DEMO_OUT)/placement.json --viz --glb --generate composite
	@echo "wrote $(DEMO_OUT)/placement.json, placement.png (picture), placement.glb (3D), placement.generated.png (the composite: the chair in the photo) and placement.bundle/"

test: setup
	$(PY) -m pytest tests

clean-venv:
	rm -rf $(VENV)

# Two commands on a fresh machine: `make demo` (the main job on the shipped defaults) and `make test`.
# Both create ./.venv on first use and install what they need (torch pinned to the CPU build 2.13.0).
PYTHON ?= python3
VENV ?= .venv
PY := $(VENV)/bin/python
PUSHCTL := $(VENV)/bin/pushctl
DEMO_OUT ?= out/demo

.PHONY: install demo test lint bench clean

install: $(VENV)/.installed

$(VENV)/.installed: pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet torch==2.13.0
	$(PY) -m pip install --quiet -e '.[dev,ray,minari]'
	touch $@

demo: install
	$(PUSHCTL) control run --task forward --shape U --model deep --runs 3 \
		--render $(DEMO_OUT)/forward_U.gif --plot $(DEMO_OUT)/forward_U.png

test: install
	$(PY) -m pytest

lint: install
	$(VENV)/bin/ruff check pushdata pushmodels pushcontrol cli tests scripts
	$(VENV)/bin/mypy

clean:
	rm -rf $(VENV) out .pytest_cache

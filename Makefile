# Two commands on a fresh machine: `make demo` and `make test`.
#
# Each makes (or reuses) a virtual environment, installs torch (the CPU build where one can be
# had: an unpinned torch pulls a multi-GB CUDA build) and this package with its test extras, then
# runs. A stamp file in the environment records the install, so the next call starts at once;
# editing pyproject.toml, or an environment that no longer works, installs again.
#
#   make test                 the README's test command: python -m pytest -q
#   make demo                 nicol-drake demo --seed 0 --out demo
#   make venv                 only the environment
#   make clean-venv           remove the environment
#   VENV=/tmp/env make test   another environment (default .venv)
#   PYTEST_ARGS="-m slow"     extra arguments for pytest

VENV ?= .venv
PYTHON ?= $(shell command -v python3.11 2>/dev/null || command -v python3)
TORCH_PIN ?= torch==2.13.0
TORCH_CPU_INDEX ?= https://download.pytorch.org/whl/cpu
PYTEST_ARGS ?=

VENV_PYTHON := $(VENV)/bin/python
STAMP := $(VENV)/.nicol_drake-installed
PIP := $(VENV_PYTHON) -m pip --disable-pip-version-check

# An environment "works" when its Python runs (isolated: not from this folder), imports this
# package and finds torch and Drake; one that does not is installed again even if its stamp is
# newer than pyproject.toml.
VENV_WORKS := $(shell $(VENV_PYTHON) -I -c "import importlib.util as u, nicol_drake; \
	assert u.find_spec('torch') and u.find_spec('pydrake')" >/dev/null 2>&1 && echo yes)
ifneq ($(VENV_WORKS),yes)
.PHONY: $(STAMP)
endif

.PHONY: test demo venv clean-venv

test: $(STAMP)
	$(VENV_PYTHON) -m pytest -q $(PYTEST_ARGS)

demo: $(STAMP)
	$(VENV)/bin/nicol-drake demo --seed 0 --out demo

venv: $(STAMP)

$(STAMP): pyproject.toml
	@if ! $(VENV_PYTHON) -c "import sys" >/dev/null 2>&1; then \
		echo "creating the virtual environment $(VENV) with $(PYTHON)"; \
		rm -rf "$(VENV)" && $(PYTHON) -m venv "$(VENV)"; \
	fi
	$(PIP) install --quiet --upgrade pip
	@# the CPU wheel index when it answers within a few seconds (name lookup included), otherwise
	@# the plain pin (the CPU build on macOS and Windows, and wherever pip's index serves one)
	@if $(VENV_PYTHON) -c "import sys, threading, urllib.request as u; answer = []; \
		t = threading.Thread(target=lambda: answer.append(u.urlopen(sys.argv[1] + '/torch/', timeout=5)), daemon=True); \
		t.start(); t.join(8); sys.exit(0 if answer else 1)" "$(TORCH_CPU_INDEX)" >/dev/null 2>&1 \
		&& $(PIP) install --quiet --timeout 30 --retries 1 --index-url "$(TORCH_CPU_INDEX)" "$(TORCH_PIN)"; then \
		echo "installed $(TORCH_PIN) from $(TORCH_CPU_INDEX)"; \
	else \
		echo "no CPU build from $(TORCH_CPU_INDEX): installing $(TORCH_PIN) from the configured index"; \
		$(PIP) install --quiet "$(TORCH_PIN)"; \
	fi
	$(PIP) install --quiet -e ".[test]"
	@# numba compiles the sphere tier's kernels on their first use (about a minute on a new
	@# machine, cached beside them): once here, not inside the first plan
	@echo "compiling the sphere tier's and the perception's kernels (numba, once)"
	$(VENV_PYTHON) -c "from nicol_drake.collision import CollisionChecker; CollisionChecker(threads=1)"
	$(VENV_PYTHON) -c "from nicol_drake.perception.cloud import warm_up; warm_up()"
	@touch "$@"

clean-venv:
	rm -rf "$(VENV)"

# docs/results.md, regenerated from the commands of experiments/results.py (its registry of result
# sections; each writes docs/results/<section>.md, then docs/results.md is assembled from them):
#   make results                              every section (a missing dataset is generated first)
#   make results SECTIONS=collision,model     some sections (`experiments/results.py --list`)
#   make results NO_DATA=1                    skip a section whose dataset is missing
#   make results MISSING=1                    only the sections not regenerated yet
SECTIONS ?=
NO_DATA ?=
MISSING ?=
_TRUE := 1 yes true

.PHONY: results
results: $(STAMP)
	$(VENV_PYTHON) experiments/results.py $(RESULTS_ARGS)

RESULTS_ARGS = $(strip $(if $(SECTIONS),--sections "$(SECTIONS)") $(if $(filter $(_TRUE),$(NO_DATA)),--no-data) \
	$(if $(filter $(_TRUE),$(MISSING)),--missing))

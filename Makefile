# make run  : create .venv if missing, install, run the main job on its embedded default
# make test : create .venv if missing, install, run mypy, ruff and the whole test suite
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: run test lint typecheck install clean sysdeps

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)

# MuJoCo's headless renderer needs EGL (Mesa); install it from Debian when it is missing.
sysdeps:
	@if ! ldconfig -p | grep -q "libEGL.so.1"; then \
	  echo "installing libegl1 libgl1-mesa-dri (headless MuJoCo rendering)"; \
	  apt-get update -qq && apt-get install -y -qq libegl1 libgl1-mesa-dri; \
	fi

$(STAMP): $(BIN)/python pyproject.toml setup.py constraints.txt | sysdeps
	$(BIN)/python -m pip install --quiet --upgrade "pip==26.3"
	$(BIN)/python -m pip install --quiet -c constraints.txt -e ".[rl,distributed,dev]"
	touch $(STAMP)

install: $(STAMP)

run: $(STAMP)
	$(BIN)/assemblyzoo run

lint: $(STAMP)
	$(BIN)/ruff check .

# mypy sees the installed layout (DESIGN §1: envs/ is assemblyzoo.envs, ...) through a tree of
# links under build/mypy, since it cannot follow the editable install's import hook.
typecheck: $(STAMP)
	@rm -rf build/mypy/assemblyzoo && mkdir -p build/mypy/assemblyzoo
	@for f in assemblyzoo/*; do ln -s ../../../$$f build/mypy/assemblyzoo/; done
	@for d in envs planners policies training assets; do ln -s ../../../$$d build/mypy/assemblyzoo/$$d; done
	cd build/mypy && ../../$(BIN)/mypy --config-file ../../pyproject.toml -p assemblyzoo

test: $(STAMP) typecheck
	$(BIN)/ruff check .
	$(BIN)/python -m pytest

clean:
	rm -rf $(VENV) runs .pytest_cache build

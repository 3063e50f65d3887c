# make run  : create .venv if missing, install, run the main job on its embedded default
# make test : create .venv if missing, install, run mypy, ruff and the whole test suite on
#             every core (pytest-xdist; mypy's cache stays in build/mypy between runs)
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

.PHONY: run test lint typecheck install clean clean-runs sysdeps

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
	@# setuptools tells every editable install, as a warning, that a folder named like the
	@# package may shadow it (ours is the package): that one informational message is dropped.
	@# --no-compile, then compileall on every core: pip compiles on one core (86 s here against
	@# 43 s without); bytecode is needed up front, since PYTHONDONTWRITEBYTECODE (set on these
	@# machines) stops Python from writing it on first import. Like pip, files that do not
	@# compile (a package's Python 2 examples) are skipped without failing the install.
	PYTHONWARNINGS="ignore:Editable installation" \
	  $(BIN)/python -m pip install --quiet --no-compile -c constraints.txt \
	  -e ".[rl,distributed,dev]"
	@$(BIN)/python -m compileall -qq -j 0 $(VENV)/lib > /dev/null || true
	touch $(STAMP)

install: $(STAMP)

run: $(STAMP)
	$(BIN)/assemblyzoo run

lint: $(STAMP)
	$(BIN)/ruff check .

# mypy sees the installed layout (docs/architecture.md: envs/ is assemblyzoo.envs, ...) through a
# tree of links under build/mypy, since it cannot follow the editable install's import hook. Its
# cache is kept between runs outside the tree, beside numba's (the tree's paths are relative, so
# every checkout of this machine shares it), and only changed modules are checked again.
MYPY_CACHE ?= $(HOME)/.cache/assemblyzoo/mypy
typecheck: $(STAMP)
	@rm -rf build/mypy/assemblyzoo && mkdir -p build/mypy/assemblyzoo
	@for f in assemblyzoo/*; do ln -s ../../../$$f build/mypy/assemblyzoo/; done
	@for d in envs planners policies training assets; do ln -s ../../../$$d build/mypy/assemblyzoo/$$d; done
	cd build/mypy && ../../$(BIN)/mypy --config-file ../../pyproject.toml --cache-dir "$(MYPY_CACHE)" \
	  -p assemblyzoo

# -n auto: one pytest worker per core; --dist loadscope keeps a module's tests on one worker so
# that its module-scoped fixtures (a main job, trained policies) are built once; tests marked
# slow run too (pytest -m "not slow" skips them)
test: $(STAMP) typecheck
	$(BIN)/ruff check .
	$(BIN)/python -m pytest -n auto --dist loadscope

# the environment and build outputs; a user's runs/ (reports, datasets, policies) stays
clean:
	rm -rf $(VENV) .pytest_cache .ruff_cache .hypothesis build

# the main job's and benches' outputs under runs/ (separate from clean on purpose)
clean-runs:
	@echo "deleting runs/ (main-job reports, datasets, policies)"
	rm -rf runs

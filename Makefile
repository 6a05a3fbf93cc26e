# Quick start:  make lab   (JupyterLab on the course)   |   make test   (the whole suite)
PYTHON ?= python3
VENV   ?= .venv
BIN    := $(VENV)/bin
PORT   ?= 8888

.PHONY: lab instructor-lab test install install-test notebooks accept-translations reproduce bench solutions messages clean hub hub-stop hub-env

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --upgrade pip

# Re-install only when pyproject.toml changes.
$(VENV)/.installed-course: pyproject.toml | $(BIN)/python
	$(BIN)/python -m pip install -e '.[course]'
	touch $@

$(VENV)/.installed-test: pyproject.toml | $(BIN)/python
	$(BIN)/python -m pip install -e '.[course,test]'
	touch $@

install: $(VENV)/.installed-course
install-test: $(VENV)/.installed-test

ALLOW_ROOT := $(if $(filter 0,$(shell id -u)),--allow-root)
SELFSTUDY  := $(CURDIR)/etc/self-study
# `make lab LANG=ru` (or LANG=ru_RU.UTF-8 in the environment): the Russian edition (course/ru/), the
# lab's menus in Russian (etc/lab-ru/README.md) and lelib's messages in Russian.
RU         := $(filter ru%,$(LANG))
LAB_START  := course/$(if $(RU),ru/)00-start-here.ipynb
LAB_ARGS   := $(if $(RU),--LabApp.app_settings_dir=$(CURDIR)/etc/lab-ru)

# Self-study: the repository is the lab's root (course/, solutions/, docs/method.md), and
# etc/self-study comes first on the Jupyter config path for this launch only: no nbgrader UI
# (menu, Validate, Create Assignment), no news pop-up, no update check.
lab: install
	$(if $(RU),LELIB_LANG=ru) JUPYTER_CONFIG_PATH=$(SELFSTUDY)$(if $(JUPYTER_CONFIG_PATH),:$(JUPYTER_CONFIG_PATH)) $(abspath $(BIN))/jupyter lab --ServerApp.root_dir=$(CURDIR) --LabApp.default_url=/lab/tree/$(LAB_START) --port=$(PORT) $(LAB_ARGS) $(ALLOW_ROOT)

# The instructor's lab: nbgrader's UI on the course directory assignments/.
instructor-lab: install
	cd assignments && $(abspath $(BIN))/jupyter lab --port=$(PORT) $(LAB_ARGS) $(ALLOW_ROOT)

test: install-test hub-env
	$(BIN)/python -m pytest

reproduce: install
	$(BIN)/lelib reproduce --out out

# roboticstoolbox-python is the benchmark's second peer (its batched C rne), not a test need
bench: install-test
	$(BIN)/python -m pip install roboticstoolbox-python
	$(BIN)/python benchmarks/run.py

# Every .ipynb from its text source (notebooks/**/*.md), then the solutions from the assignments.
notebooks: install
	$(BIN)/python notebooks/build.py
	$(BIN)/lelib solutions

# After translating a changed English cell: record every (English, Russian) cell pair as up to
# date in notebooks/translations.lock (tests/test_editions.py fails on English changed alone).
accept-translations: install
	$(BIN)/python notebooks/build.py --accept-translations

solutions: install
	$(BIN)/lelib solutions

# The course hub (deploy/hub/README.md): JupyterHub on 127.0.0.1:$(HUB_PORT), run as root.
# Every account runs its server from $(HUB_ENV): outside the repository (students need not be
# able to read it), built from a Python every account can execute ($(HUB_PYTHON), not a
# per-user install), holding a copy of the project with the course and hub extras — refreshed
# whenever lelib's sources change.
HUB_PYTHON ?= /usr/bin/python3
HUB_ENV    ?= /opt/lelib-hub/venv
HUB_PORT   ?= 8000
HUB_ARGS   ?=
CHP        := deploy/hub/node_modules/.bin/configurable-http-proxy
LELIB_SOURCES := $(shell find lelib -type f \( -name '*.py' -o -name '*.j2' -o -name '*.json' \) 2>/dev/null)

$(HUB_ENV)/bin/python:
	$(HUB_PYTHON) -m venv $(HUB_ENV)

$(HUB_ENV)/.deps: pyproject.toml | $(HUB_ENV)/bin/python
	$(HUB_ENV)/bin/python -m pip install '.[course,hub]'
	touch $@

$(HUB_ENV)/.lelib: $(LELIB_SOURCES) $(HUB_ENV)/.deps
	$(HUB_ENV)/bin/python -m pip install --no-deps --force-reinstall .
	rm -rf build
	touch $@

$(CHP): deploy/hub/package-lock.json
	npm ci --prefix deploy/hub --no-audit --no-fund
	touch $@

hub-env: $(HUB_ENV)/.lelib $(CHP)

hub: hub-env
	$(HUB_ENV)/bin/python deploy/hub/hubctl.py start --port $(HUB_PORT) $(HUB_ARGS)

hub-stop:
	$(HUB_ENV)/bin/python deploy/hub/hubctl.py stop

# The message catalogs (lelib/locale/<lang>/LC_MESSAGES/lelib.po, .mo): every _("...") of lelib
# extracted, the .po updated (new messages untranslated: tests/test_i18n.py names them), the .mo compiled.
messages: install-test
	mkdir -p build
	$(BIN)/pybabel extract --no-location --sort-output --project=lelib -o build/lelib.pot lelib
	$(BIN)/pybabel update -i build/lelib.pot -d lelib/locale -D lelib --width=100 --ignore-obsolete -N
	$(BIN)/pybabel compile -d lelib/locale -D lelib --statistics

clean:
	rm -rf $(VENV) build *.egg-info .pytest_cache

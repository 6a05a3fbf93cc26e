# Quick start:  make lab   (JupyterLab on the course)   |   make test   (the whole suite)
PYTHON ?= python3
VENV   ?= .venv
BIN    := $(VENV)/bin
PORT   ?= 8888

.PHONY: lab test install install-test notebooks reproduce bench solutions clean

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

lab: install
	cd course && $(abspath $(BIN))/jupyter lab 00-start-here.ipynb --port=$(PORT) --LabApp.default_url=/lab/tree/00-start-here.ipynb \
		$(if $(filter 0,$(shell id -u)),--allow-root)

test: install-test
	$(BIN)/python -m pytest

reproduce: install
	$(BIN)/lelib reproduce --out out

bench: install-test
	$(BIN)/python benchmarks/run.py

# Every .ipynb from its text source (notebooks/**/*.md), then the solutions from the assignments.
notebooks: install
	$(BIN)/python notebooks/build.py
	$(BIN)/lelib solutions

solutions: install
	$(BIN)/lelib solutions

clean:
	rm -rf $(VENV) build *.egg-info .pytest_cache

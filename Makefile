# Two entry points that do all set-up on a fresh machine: `make demo` and `make test`.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
STAMP := $(VENV)/.installed

$(STAMP): setup.cfg pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install -q --upgrade pip
	$(BIN)/pip install -q -e '.[test]'
	touch $(STAMP)

.PHONY: install demo test bench
install: $(STAMP)

demo: $(STAMP)
	$(BIN)/lsao render --demo --zoom 0.75 --out out/demo_lit.png --out out/demo.exr
	$(BIN)/lsao render --demo --zoom 0.75 --mode ao --out out/demo_ao.png

test: $(STAMP)
	$(BIN)/python -m pytest -q

bench: $(STAMP)
	$(BIN)/lsao bench --out docs/benchmark.md
	$(BIN)/lsao bench accuracy --out docs/accuracy.md

# Everything a fresh machine needs: `make run` reproduces the paper, `make test` runs the suite.
PYTHON ?= python3
VENV   ?= .venv
BIN    := $(VENV)/bin
OUT    ?= out

.PHONY: run test test-fast bench lint clean install

$(BIN)/sourceseek: pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet -e ".[test,ros]"
	@touch $@

install: $(BIN)/sourceseek

run: install
	$(BIN)/sourceseek reproduce --out $(OUT)

test: install lint
	$(BIN)/python -m pytest -q

test-fast: install
	$(BIN)/python -m pytest -q -x -m "not slow and not ros"

bench: install
	$(BIN)/python benchmarks/run_all.py

lint: install
	$(BIN)/ruff check src tests benchmarks
	$(BIN)/codespell src tests benchmarks docs examples README.md

clean:
	rm -rf $(VENV) $(OUT) .pytest_cache

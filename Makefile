# Everything a fresh machine needs: `make run` reproduces the paper, `make test` runs the suite.
PYTHON ?= python3
VENV   ?= .venv
BIN    := $(VENV)/bin
OUT    ?= out

.PHONY: run test test-fast test-bare bench lint docs clean install

$(BIN)/sourceseek: pyproject.toml
	$(PYTHON) -m venv $(VENV)
	$(BIN)/pip install --quiet --upgrade pip
	$(BIN)/pip install --quiet -e ".[test,ros,docs,tune,dask,irsim]"
	@touch $@

install: $(BIN)/sourceseek

run: install
	$(BIN)/sourceseek reproduce --out $(OUT)
	$(BIN)/python tools/readme_results.py $(OUT)/summary.md README.md

# the docs site, strict: the generated pages (CLI, keys, parameters) and make run's report
docs: install
	@test -f $(OUT)/report.md || $(BIN)/sourceseek reproduce --out $(OUT)
	$(BIN)/python tools/gen_docs.py $(OUT)
	$(BIN)/mkdocs build --strict --quiet

# the whole suite with its coverage (the floor is [tool.coverage.report] fail_under), on every
# core (the tests are independent; WORKERS=0 runs them in this process)
WORKERS ?= auto
test: install lint
	$(BIN)/python -m pytest -q -n $(WORKERS) --cov=sourceseek --cov-report=term:skip-covered

test-fast: install
	$(BIN)/python -m pytest -q -x -m "not slow and not ros"

# the package as a user installs it, no extras (`pip install .`), in an environment of its own:
# the tests that need no extra, among them the errors that say which extra to install
BARE ?= .venv-bare
test-bare:
	$(PYTHON) -m venv $(BARE)
	$(BARE)/bin/pip install --quiet --upgrade pip
	$(BARE)/bin/pip install --quiet . pytest pytest-xdist hypothesis
	$(BARE)/bin/python -c "import sourceseek, sys; assert 'site-packages' in sourceseek.__file__"
	$(BARE)/bin/python -m pytest -q -n $(WORKERS) -p no:cacheprovider -m "not slow and not ros"

bench: install
	$(BIN)/python benchmarks/run_all.py

lint: install
	$(BIN)/ruff format --check src tests benchmarks tools
	$(BIN)/ruff check src tests benchmarks tools
	$(BIN)/codespell src tests benchmarks docs examples README.md
	$(BIN)/mypy src/sourceseek

clean:
	rm -rf $(VENV) $(BARE) build $(OUT) .pytest_cache .coverage site docs/reference docs/results

# Replication of Stoica & Yaesh (2002). `make replicate` and `make test` do everything on a fresh machine.
PYTHON ?= python3
VENV   := .venv
PY     := $(VENV)/bin/python
OUT    ?= figures
STAMP  := $(VENV)/.installed

.PHONY: env replicate results forensics montecarlo check book test test-fast lint browser-deps clean

env: $(STAMP)

# The environment is created from the pinned lock of the full environment, then the package itself.
$(STAMP): requirements.lock pyproject.toml
	@test -x $(PY) || $(PYTHON) -m venv $(VENV)
	$(PY) -m pip install --quiet --upgrade pip
	$(PY) -m pip install --quiet -r requirements.lock
	$(PY) -m pip install --quiet --no-deps -e .
	@touch $(STAMP)

results: env
	$(PY) -m replication run --out $(OUT)

# The forensics study (~2 min): recomputed only when the file does not record the package's source
# digest (replication.artefacts; the tests check it).
forensics: env
	$(PY) -m replication forensics --out $(OUT) --if-stale

# Monte Carlo over the Markov chain (10,000 paths, ~40 s): recomputed only when the file does not record
# the package's source digest and the same inputs.
montecarlo: env
	$(PY) -m replication montecarlo --out $(OUT) --quiet --if-stale

check: env
	$(PY) -m replication check --results $(OUT)/results.json

book: env
	PYTHON=$(PY) bash book/tools/build.sh

replicate: results forensics montecarlo check book
	$(PY) tools/readme_summary.py $(OUT)/results.json
	@echo "report: book/_build/html/index.html"

# Debian's chromium for the browser test of the book (no browser download by a test tool).
browser-deps:
	@test -x /usr/bin/chromium || { apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq chromium >/dev/null; }

# Everything, on both cores (pytest-xdist). --dist loadscope keeps each test module on one worker, so a
# module's fixtures (two runs of the command line, the corpus, the built book) are computed once.
test: env browser-deps
	$(PY) -m ruff check replication tests tools benchmarks
	$(PY) -m pytest -q -n 2 --dist loadscope

# For development (under a minute): no book, no browser, none of the tests marked slow.
test-fast: env
	$(PY) -m ruff check replication tests tools benchmarks
	$(PY) -m pytest -q -n 2 --dist loadscope -m "not slow and not browser" --ignore=tests/test_book_build.py

lint: env
	$(PY) -m ruff check replication tests tools benchmarks
	$(PY) -m ruff format --check replication tests tools

clean:
	rm -rf book/_build book/_mathjax .pytest_cache .hypothesis .ruff_cache
	find . -name __pycache__ -type d -prune -exec rm -rf {} +

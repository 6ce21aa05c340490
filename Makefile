# The two set-up commands are `make demo` and `make test`; each does everything on a fresh machine.
PYTHON ?= python3
VENV := .venv
BIN := $(VENV)/bin
HOST ?= 127.0.0.1
PORT ?= 8000
# The local demo serves plain HTTP on loopback, so secure-only cookies and the HTTPS redirect are off.
# The demo's simulated crowd (make demo-crowd) comes from one address: no per-address start limit.
DEMO_ENV := DJANGO_HTTPS=0 EVALSITE_STARTS_PER_ADDRESS=0

# The embedded default data: the default actor's corpus, its four voices, the demo studies.
# DEMO_SIZE=small builds a smaller corpus (4 sentences per emotion, 192 px) under var/demo-small,
# with a database of its own, in a few minutes.
ifeq ($(DEMO_SIZE),small)
DEMO_VAR := $(CURDIR)/var/demo-small
DEMO_RECORD_ARGS := --sentences-per-emotion 4 --size 192
DEMO_BUILD_ARGS := --size 192
else
DEMO_VAR := $(CURDIR)/var
DEMO_RECORD_ARGS := --sentences-per-emotion 30
DEMO_BUILD_ARGS :=
endif
DEMO_CORPUS := $(DEMO_VAR)/corpus/default
DEMO_ENV += VTTS_VAR_DIR=$(DEMO_VAR) EVALSITE_VAR_DIR=$(DEMO_VAR)

.PHONY: demo demo-crowd test test-fast test-postgres lint serve clean-venv

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet --upgrade pip

# One stamp per lock file: reinstall only when the lock changes.
$(VENV)/.lock-runtime: requirements/lock.txt | $(BIN)/python
	$(BIN)/python -m pip install --quiet --require-hashes -r requirements/lock.txt
	touch $@

$(VENV)/.lock-test: requirements/lock-test.txt | $(BIN)/python
	$(BIN)/python -m pip install --quiet --require-hashes -r requirements/lock-test.txt
	touch $@ $(VENV)/.lock-runtime

$(DEMO_CORPUS)/corpus.json: | $(VENV)/.lock-runtime
	@bash scripts/ensure-festival
	mkdir -p $(dir $(DEMO_CORPUS))
	$(BIN)/python -m synthesis record-corpus $(DEMO_CORPUS) $(DEMO_RECORD_ARGS) --preview

demo: $(VENV)/.lock-runtime $(DEMO_CORPUS)/corpus.json
	@echo "default actor corpus: $(DEMO_CORPUS) (contact sheet: $(DEMO_CORPUS)/preview.png)"
	$(DEMO_ENV) $(BIN)/python manage.py migrate --noinput --verbosity 0
	$(DEMO_ENV) $(BIN)/python manage.py demo_build $(DEMO_BUILD_ARGS)
	$(DEMO_ENV) $(BIN)/python manage.py demo_setup --base-url http://$(HOST):$(PORT)
	$(DEMO_ENV) $(BIN)/python manage.py collectstatic --noinput --verbosity 0
	$(DEMO_ENV) BIN=$(BIN) scripts/serve-with-worker --bind $(HOST):$(PORT) --workers 2 --access-logfile - --log-level warning

# Simulated participants for the running demo (make demo in another terminal), so that the results
# pages show an analysis at once.
demo-crowd: $(VENV)/.lock-runtime
	$(DEMO_ENV) $(BIN)/python manage.py demo_crowd --base-url http://$(HOST):$(PORT)

serve: $(VENV)/.lock-runtime
	$(BIN)/python manage.py migrate --noinput
	$(BIN)/python manage.py collectstatic --noinput --verbosity 0
	# gthread workers of 2 threads, each taking at most 100 connections so that a crowd arriving at
	# once is spread over all of them (docs/reliability.md, the load runs of issue 9).
	BIN=$(BIN) scripts/serve-with-worker --bind $(HOST):$(PORT) --workers $${WEB_CONCURRENCY:-3} \
	  --worker-class gthread --threads 2 --worker-connections $${WORKER_CONNECTIONS:-100} --access-logfile -

# The whole suite on SQLite and, side by side with it, the site's database tests on PostgreSQL
# (scripts/run-tests); each lists its slowest 20 tests at the end.
test: $(VENV)/.lock-test
	@bash scripts/ensure-festival
	@bash scripts/ensure-chromium
	@bash scripts/run-tests $(BIN)/python $(PYTEST_ARGS)

# The inner loop: everything but the tests marked slow (whole pipelines, corpora, servers) and the
# browser tests, on SQLite over two pytest-xdist workers (TEST_WORKERS=N); 2.5-4 minutes on the
# 2-core machine. `make test` stays the full check.
test-fast: $(VENV)/.lock-test
	@bash scripts/ensure-festival
	@$(BIN)/python -m pytest -m "not slow and not browser" -q -n "$${TEST_WORKERS:-2}" --dist load $(PYTEST_ARGS); status=$$?; \
	  if [ $$status -eq 5 ]; then echo "make test-fast: pytest collected no tests"; fi; exit $$status

# The site's database tests once more against a real PostgreSQL server (Debian's, started under var/pg).
test-postgres: $(VENV)/.lock-test
	@bash scripts/run-tests --postgres-only $(BIN)/python $(PYTEST_ARGS)

lint: $(VENV)/.lock-test
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .

clean-venv:
	rm -rf $(VENV)

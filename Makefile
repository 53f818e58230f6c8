# The study's two commands are `make study` and `make test`; both build .venv on first use.
#
#   make venv    create .venv and install the pinned dependencies (torch first)
#   make test    the test suite and every notebook in fast mode (GO1STUDY_FAST=1), on every core
#   make study   every notebook in full mode, in order; executed copies go to outputs/notebooks/,
#                each notebook's wall time to outputs/study_times.csv; then builds the book and
#                redraws the README's results section from the new data/results/
#   make book    the reader's edition: a static HTML site of the executed notebooks in outputs/book/
#   make lab     JupyterLab on notebooks/ (the .py notebooks open as notebooks, go1study kernel)
#   make bench   the batched training env's steps/s against raw mj_step doing the same physics
#
# `make study FAST=1` runs the whole study in fast mode (a smoke run of the full pipeline); its
# executed notebooks, times and site go to outputs/notebooks_fast/, study_times_fast.csv, book_fast/.

SHELL := /bin/bash
.SHELLFLAGS := -euo pipefail -c
.DEFAULT_GOAL := test

VENV := .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed
# The torch pin lives in pyproject.toml only; it is installed on its own, first, so that
# the rest of the dependencies resolve against that build.
TORCH := $(shell sed -n 's/^[[:space:]]*"\(torch==[^"]*\)".*/\1/p' pyproject.toml)

NOTEBOOK_SRC := $(sort $(wildcard notebooks/[0-9][0-9]_*.py))
NOTEBOOKS := $(NOTEBOOK_SRC:.py=.ipynb)
FAST ?=
# pytest-xdist workers for make test: the notebooks run in order on one, the tests spread over all.
TEST_WORKERS ?= auto
STUDY_OUT := outputs/notebooks$(if $(FAST),_fast)
STUDY_TIMES := outputs/study_times$(if $(FAST),_fast).csv
BOOK_OUT := outputs/book$(if $(FAST),_fast)

.PHONY: venv test study book lab bench notebooks clean

venv: $(STAMP)

$(STAMP): pyproject.toml
	@test -n "$(TORCH)" || { echo "no torch==VERSION pin found in pyproject.toml" >&2; exit 1; }
	test -x $(PY) || python3 -m venv $(VENV)
	$(PY) -m pip install --upgrade pip
	$(PY) -m pip install "$(TORCH)"
	$(PY) -m pip install -e '.[tune,cluster,book,lab]'
	# The notebooks' kernel, in the venv's prefix (not the user's home): it runs this venv's python.
	$(PY) -m ipykernel install --sys-prefix --name go1study --display-name 'Python (go1study)'
	touch $@

# The jupytext py:percent files are the source; the .ipynb files are built (and ignored by git).
notebooks/%.ipynb: notebooks/%.py $(STAMP)
	$(VENV)/bin/jupytext --quiet --to ipynb --set-kernel go1study --output $@ $<

notebooks: $(NOTEBOOKS)

test: $(STAMP) $(NOTEBOOKS)
	GO1STUDY_FAST=1 $(PY) -m pytest -q -n $(TEST_WORKERS) --dist loadgroup tests --nbmake --nbmake-timeout=600 $(NOTEBOOKS)

# Each notebook runs with notebooks/ as its working directory, as under nbmake; the executed
# copy is written to outputs/notebooks/ (the output path is relative to the notebook's folder).
study: $(STAMP) $(NOTEBOOKS)
	mkdir -p $(STUDY_OUT)
	@echo "notebook,wall_s" > $(STUDY_TIMES).tmp
	@for nb in $(NOTEBOOKS); do \
	  start=$$(date +%s); echo "== $$nb: started $$(date +%H:%M:%S)"; \
	  GO1STUDY_FAST=$(FAST) $(VENV)/bin/jupyter-execute --output='../$(STUDY_OUT)/{notebook_name}' $$nb; \
	  wall=$$(( $$(date +%s) - start )); echo "== $$nb: done in $$wall s"; \
	  echo "$$(basename $$nb .ipynb),$$wall" >> $(STUDY_TIMES).tmp; \
	done
	@mv $(STUDY_TIMES).tmp $(STUDY_TIMES)
	@echo "executed notebooks are in $(STUDY_OUT)/; wall time of each (also in $(STUDY_TIMES)):"
	@awk -F, 'NR == 1 { print "| notebook | wall time |"; print "| --- | --- |"; next } \
	  { printf "| %s | %d s (%.1f min) |\n", $$1, $$2, $$2 / 60; total += $$2 } \
	  END { printf "| total | %d s (%.1f min) |\n", total, total / 60 }' $(STUDY_TIMES)
	@$(MAKE) --no-print-directory book
	$(if $(FAST),,$(PY) -m go1study.book readme)

# The reader's edition (go1study/book.py) from the executed notebooks of the last `make study`.
book: $(STAMP)
	GO1STUDY_FAST=$(FAST) $(PY) -m go1study.book build --notebooks $(STUDY_OUT) --out $(BOOK_OUT)

# JupyterLab on notebooks/ with the repository's config (.jupyter/): the .py sources open as
# notebooks and edits are saved back to them; the go1study kernel runs them. Open the URL it prints.
lab: $(STAMP)
	JUPYTER_CONFIG_DIR=$(CURDIR)/.jupyter $(VENV)/bin/jupyter lab

bench: $(STAMP)
	$(PY) benchmarks/bench_env.py

clean:
	rm -rf notebooks/*.ipynb outputs/notebooks outputs/notebooks_fast outputs/book outputs/book_fast .pytest_cache

# f4bif: `make figures` reproduces the paper's figures, `make test` runs the test suite.
PY      ?= python3
VENV    := .venv
VPY     := $(VENV)/bin/python
STAMP   := $(VENV)/.installed
SYSSTAMP := $(VENV)/.system-packages

.PHONY: all venv system-packages test figures bench clean

all: test

$(STAMP): pyproject.toml
	test -x $(VPY) || $(PY) -m venv $(VENV)
	$(VPY) -m pip install --quiet --upgrade pip
	$(VPY) -m pip install --quiet -e '.[test]'
	touch $(STAMP)

venv: $(STAMP)

# AUTO-07p (and gfortran, which it compiles models with) for the cross-checks in the test suite.
$(SYSSTAMP):
	@if ! command -v auto-07p >/dev/null 2>&1 || ! command -v gfortran >/dev/null 2>&1; then \
	  echo "installing auto-07p and gfortran"; \
	  SUDO=$$( [ "$$(id -u)" = 0 ] || echo sudo ); \
	  $$SUDO env DEBIAN_FRONTEND=noninteractive apt-get update -q && \
	  $$SUDO env DEBIAN_FRONTEND=noninteractive apt-get install -y -q auto-07p gfortran; \
	fi
	@mkdir -p $(VENV) && touch $(SYSSTAMP)

system-packages: $(SYSSTAMP)

test: $(STAMP) $(SYSSTAMP)
	OMP_NUM_THREADS=1 MPLBACKEND=Agg $(VPY) -m pytest -q

bench: $(STAMP) $(SYSSTAMP)
	OMP_NUM_THREADS=1 MPLBACKEND=Agg $(VPY) benchmarks/run_all.py

figures: $(STAMP)
	MPLBACKEND=Agg $(VPY) -m f4bif.figures

clean:
	rm -rf $(VENV) results/*.h5 results/*.png results/*.csv results/REPORT.md

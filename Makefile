# f4bif: `make figures` reproduces the paper's figures, `make test` runs the test suite.
PY      ?= python3
VENV    := .venv
VPY     := $(VENV)/bin/python
STAMP   := $(VENV)/.installed
SYSSTAMP := $(VENV)/.system-packages
FIGS    := fig1 fig2 fig3 fig4 fig5 fig6 fig7 fig8 fig9 fig10 fig11 fig12
PYTEST_ARGS ?=
# worker processes of `make figures` (empty: one per CPU; 1: one at a time)
JOBS    ?=

.PHONY: all venv aot system-packages test figures f16 bench clean $(FIGS)

all: test

$(STAMP): pyproject.toml
	test -x $(VPY) || $(PY) -m venv $(VENV)
	$(VPY) -m pip install --quiet --upgrade pip
	$(VPY) -m pip install --quiet -e '.[test]'
	touch $(STAMP)

venv: $(STAMP)

# The ahead-of-time compiled equilibrium and simulation kernels (f4bif/model/aot.py), rebuilt when their source
# (or the processor) changed.
aot: $(STAMP)
	@OMP_NUM_THREADS=1 $(VPY) -m f4bif.model.aot --if-missing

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

# pytest exit status 5 means no test was collected: a failure here, said plainly.
test: $(STAMP) $(SYSSTAMP) aot
	@OMP_NUM_THREADS=1 MPLBACKEND=Agg $(VPY) -m pytest -q $(PYTEST_ARGS); rc=$$?; \
	  if [ $$rc -eq 5 ]; then echo "make test: pytest collected no tests" >&2; exit 1; fi; exit $$rc

bench: $(STAMP) $(SYSSTAMP) aot
	@if [ -f benchmarks/run_all.py ]; then \
	  OMP_NUM_THREADS=1 MPLBACKEND=Agg $(VPY) benchmarks/run_all.py; \
	else \
	  for f in benchmarks/bench_*.py; do [ -f "$$f" ] || continue; echo "== $$f"; \
	    OMP_NUM_THREADS=1 MPLBACKEND=Agg $(VPY) "$$f" || exit 1; done; \
	fi

figures: $(STAMP) aot
	OMP_NUM_THREADS=1 MPLBACKEND=Agg $(VPY) -m f4bif.figures $(if $(JOBS),--jobs $(JOBS))

# The F-16 low-fidelity bifurcation study: results/f16_*.h5, results/f16_*.png, results/F16_REPORT.md.
f16: $(STAMP) aot
	OMP_NUM_THREADS=1 MPLBACKEND=Agg $(VPY) -m f4bif.figures.f16_study

# One figure: `make fig3` runs f4bif/figures/fig3_*.py and updates results/REPORT.md.
$(FIGS): $(STAMP) aot
	OMP_NUM_THREADS=1 MPLBACKEND=Agg $(VPY) -m f4bif.figures $@

clean:
	rm -rf $(VENV) f4bif/model/_aot results/*.h5 results/*.png results/*.csv results/REPORT.md results/.report

# Plots of every reconstructed aerodynamic coefficient (docs/reconstruction.md), and the tables themselves.
.PHONY: reconstruction-plots reconstruction
reconstruction-plots: $(STAMP)
	MPLBACKEND=Agg $(VPY) -m f4bif.calibration.plots docs/img

reconstruction: $(STAMP)
	$(VPY) -m f4bif.calibration.reconstruct

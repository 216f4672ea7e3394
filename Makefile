# uvtool developer entry points. `make demo` and `make test` work on a fresh clone.
PYTHON ?= python3
VENV   := .venv
BIN    := $(VENV)/bin
# the runtime (what `pip install uvtool` gives: permissive licences only) for the demo; the
# test extras and the optional GPL solvers on top for the tests, so that every backend is tested
RUNTIME := $(VENV)/.runtime
TESTING := $(VENV)/.testing
# the checkout on sys.path (a .pth line), as `setup.py develop` did: setuptools' default editable
# install hooks every import through a finder that costs each uvtool process 20-30 ms at start
# (setuptools calls the mode transitional: where it is gone, the default editable install)
EDITABLE := --config-settings editable_mode=compat -e

.PHONY: demo test bench clean

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)

$(RUNTIME): $(BIN)/python pyproject.toml setup.py uvtool/atlas/pack/_packc.c uvtool/raster/_fillc.c
	$(BIN)/python -m pip install --quiet --upgrade pip
	$(BIN)/python -m pip install --quiet $(EDITABLE) . 2>/dev/null || $(BIN)/python -m pip install --quiet -e .
	$(BIN)/python -m compileall -q uvtool  # as an installed package has them (PYTHONDONTWRITEBYTECODE may be set)
	touch $(RUNTIME)

$(TESTING): $(RUNTIME)
	$(BIN)/python -m pip install --quiet $(EDITABLE) '.[test,cholmod,cluster]' 2>/dev/null || \
		$(BIN)/python -m pip install --quiet -e '.[test,cholmod,cluster]'
	touch $(TESTING)

demo: $(RUNTIME)
	mkdir -p out
	$(BIN)/python sample_meshes/generate.py --check
	$(BIN)/uvtool unwrap sample_meshes/bumpy-disk.obj -o out/bumpy-disk-slim.obj --method slim --report out/bumpy-disk-slim.json
	$(BIN)/uvtool unwrap sample_meshes/bumpy-disk.obj -o out/bumpy-disk-lscm.ply --method lscm --report out/bumpy-disk-lscm.json
	$(BIN)/uvtool unwrap sample_meshes/torus.obj -o out/torus-atlas.obj --report out/torus-atlas.json \
		--layout out/torus-layout.png --heatmap out/torus-heatmap.png
	$(BIN)/uvtool checker-render out/torus-atlas.obj -o out/torus-render.png --size 800x600 --view grid
	$(BIN)/uvtool unwrap sample_meshes/torus.obj -o out/torus-atlas.glb
	$(BIN)/uvtool stats out/bumpy-disk-slim.obj
	$(BIN)/uvtool unwrap sample_meshes/bar-straight.obj -o out/bar-uv.obj
	$(BIN)/uvtool morph out/bar-uv.obj sample_meshes/bar-twisted.obj -o out/bar-morph --frames 5 --report out/bar-morph.json
	$(BIN)/uvtool checker-render out/bar-morph/frame_0002.obj -o out/bar-morph-t05.png --size 600x400 --view 20,20
	$(BIN)/uvtool deform out/bar-uv.obj -o out/bar-twist.obj --handles sample_meshes/bar-twist.json -m arap \
		--report out/bar-twist.json
	$(BIN)/uvtool checker-render out/bar-twist.obj -o out/bar-twist.png --size 600x400 --view 20,20
	@echo "demo outputs written to out/"

test: $(TESTING)
	$(BIN)/python -m pytest -q -n auto

bench: $(TESTING)
	$(BIN)/python benchmarks/solvers.py
	$(BIN)/python benchmarks/unwrap_disk.py
	$(BIN)/python benchmarks/atlas.py
	$(BIN)/python benchmarks/render.py
	$(BIN)/python benchmarks/batch.py

clean:
	rm -rf out .pytest_cache

# Two entry points (see README): `make demo` and `make test`. Both set themselves up.
PY ?= python3.11
CORE_VENV := .venv-core
BPY50_VENV := .venv-bpy50
BPY42_VENV := .venv-bpy42
BPY45_VENV := .venv-bpy45
# PyPI's `build` (`python -m build`: the wheel and sdist) for `make dist` and tests/binary/test_release.py
DIST_VENV := .venv-dist
BPY50 := 5.0.1
BPY45 := 4.5.17
BPY42 := 4.2.23
# The library command's --dask runs are tested with a local cluster (tests/core/test_library.py)
DASK := 'dask[distributed]>=2023.1'

.PRECIOUS: %/.dask-done
.PHONY: demo test test-core test-bpy50 test-bpy45 test-bpy42 blender-binary bench dist repo clean

$(CORE_VENV)/.done:
	$(PY) -m venv $(CORE_VENV)
	$(CORE_VENV)/bin/pip install -q 'numpy>=1.24' pytest
	touch $@

# dask.distributed is an optional dependency of the core: added to the venvs that run tests/core
%/.dask-done: %/.done
	$*/bin/pip install -q $(DASK)
	touch $@

$(BPY50_VENV)/.done:
	$(PY) -m venv $(BPY50_VENV)
	$(BPY50_VENV)/bin/pip install -q bpy==$(BPY50) scipy pytest ruptures
	touch $@

# Blender 4.2 ships numpy 1.26: keep the module's environment the same
$(BPY42_VENV)/.done:
	$(PY) -m venv $(BPY42_VENV)
	$(BPY42_VENV)/bin/pip install -q bpy==$(BPY42) 'numpy<2' pytest
	touch $@

$(BPY45_VENV)/.done:
	$(PY) -m venv $(BPY45_VENV)
	$(BPY45_VENV)/bin/pip install -q bpy==$(BPY45) pytest
	touch $@

$(DIST_VENV)/.done:
	$(PY) -m venv $(DIST_VENV)
	$(DIST_VENV)/bin/pip install -q build
	touch $@

demo: $(CORE_VENV)/.done
	$(CORE_VENV)/bin/python -m bs_segment demo

# The real `blender --background` binary for tests/binary (Debian's Blender 4.3, in a Debian 13
# root on Debian 12 machines). Under CI=true a failed setup fails the run; locally it only warns
# and tests/binary skips with the reason.
blender-binary:
	bash scripts/setup_blender_binary.sh

# The core with the newest numpy (no Blender)
test-core: $(CORE_VENV)/.done $(CORE_VENV)/.dask-done
	BSSEG_REQUIRE_DASK=1 $(CORE_VENV)/bin/python -m pytest -q tests/core

# Everything with bpy 5.0.1 (numpy 1.26): core, headless Blender, the real binary
test-bpy50: $(BPY50_VENV)/.done $(BPY50_VENV)/.dask-done $(DIST_VENV)/.done blender-binary
	BSSEG_REQUIRE_BPY=1 BSSEG_REQUIRE_DASK=1 $(BPY50_VENV)/bin/python -m pytest -q tests

# The Blender tests again with the 4.2 LTS module (legacy actions) and 4.5 LTS (slotted
# actions before 5.0 removed Action.fcurves)
test-bpy42: $(BPY42_VENV)/.done
	BSSEG_REQUIRE_BPY=1 $(BPY42_VENV)/bin/python -m pytest -q tests/blender

test-bpy45: $(BPY45_VENV)/.done
	BSSEG_REQUIRE_BPY=1 $(BPY45_VENV)/bin/python -m pytest -q tests/blender

test: test-core test-bpy42 test-bpy45 test-bpy50

# Release artefacts into dist/: the extension zip (Blender's builder, validated), the wheel, the
# sdist and SHA256SUMS (scripts/dist.py); then `make repo` writes a static extension repository
# into dist/repo/ (scripts/make_repo.py: `blender --command extension server-generate`).
dist: $(BPY50_VENV)/.done $(DIST_VENV)/.done
	$(BPY50_VENV)/bin/python scripts/dist.py --build-python $(DIST_VENV)/bin/python

repo: dist
	$(BPY50_VENV)/bin/python scripts/make_repo.py

bench: $(BPY50_VENV)/.done
	$(BPY50_VENV)/bin/python bench/accuracy.py
	$(BPY50_VENV)/bin/python bench/speed.py

clean:
	rm -rf $(CORE_VENV) $(BPY50_VENV) $(BPY45_VENV) $(BPY42_VENV) $(DIST_VENV) build dist

# Two commands (README): `make demo` and `make test`. Both set up .venv first.
PYTHON ?= $(shell command -v python3.11 2>/dev/null || command -v python3)
VENV   := .venv
BIN    := $(VENV)/bin
STAMP  := $(VENV)/.installed
OUT    ?= out

.PHONY: setup native fmus demo test clean

setup: native

$(STAMP): pyproject.toml
	$(PYTHON) -c 'import sys; assert sys.version_info[:2] == (3, 11), "Python 3.11 is required, found " + sys.version'
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet -e '.[test]'
	touch $(STAMP)

# the soil cells' C kernel (build_native.py: zig's compiler from PyPI; up-to-date libraries are kept)
native: $(STAMP)
	$(BIN)/python build_native.py

fmus: native
	$(BIN)/python build_fmu.py

demo: fmus
	$(BIN)/python examples/run_all.py --out $(OUT)

test: fmus
	$(BIN)/python -m pytest

clean:
	rm -rf build $(OUT) .pytest_cache fmu_src/turntrac/lib

# FreeMotion: `make demo` and `make test` work on a fresh machine (they create .venv first).
PYTHON ?= python3
VENV ?= .venv
PY := $(VENV)/bin/python
STAMP := $(VENV)/.installed
# CPU-only pins for CI; a GPU user can pass CONSTRAINTS= to keep their own torch build.
CONSTRAINTS ?= -c constraints/ci.txt
export MUJOCO_GL ?= egl

JS_DIR := tests/support/js
JS_STAMP := $(JS_DIR)/node_modules/.installed
NPM := $(shell command -v npm 2>/dev/null)

.PHONY: setup js demo lint test bench clean

$(STAMP): pyproject.toml constraints/ci.txt
	$(PYTHON) -m venv $(VENV)
	$(PY) -m pip install -q -e '.[tracker,batch,test]' $(CONSTRAINTS)
	touch $(STAMP)

# three.js (GLTFLoader), the glTF export's second reader in the tests; where npm is missing or
# cannot reach its registry, that test is skipped and says why.
$(JS_STAMP): $(JS_DIR)/package.json $(JS_DIR)/package-lock.json
	(cd $(JS_DIR) && npm ci --no-audit --no-fund --loglevel=error && touch node_modules/.installed) \
		|| echo "note: three.js could not be installed; the GLTFLoader test will be skipped"

js: $(if $(NPM),$(JS_STAMP),)

setup: $(STAMP) js

demo: setup
	rm -rf out/demo
	$(VENV)/bin/freemotion generate "a person walks forward" --llm builtin --out out/demo

# ruff (pyflakes, pycodestyle, isort, bugbear, pyupgrade) and mypy, configured in pyproject.toml.
lint: setup
	$(PY) -m ruff check freemotion tests bench
	$(PY) -m mypy

test: lint
	$(PY) -m pytest -q -x -p no:cacheprovider --durations=15 -n auto --maxprocesses 8 --dist loadgroup --no-loadscope-reorder

bench: setup
	$(VENV)/bin/freemotion bench commands --json
	$(VENV)/bin/freemotion bench render --json
	$(VENV)/bin/freemotion bench viewer --json
	$(VENV)/bin/freemotion bench agents --json
	$(VENV)/bin/freemotion bench sim --json

clean:
	rm -rf $(VENV) out $(JS_DIR)/node_modules

# The two commands a newcomer runs: `make demo` and `make test`.
# Each creates .venv when it is missing and installs what it needs.
PYTHON ?= python3
VENV ?= .venv
BIN := $(VENV)/bin
OUT ?= out

.PHONY: demo test lint browser figures clean

# The venv installs with uv (bootstrapped by pip): the same packages as pip in seconds, not minutes.
# Compiled to bytecode as pip does (uv does not by default): where PYTHONDONTWRITEBYTECODE is
# set, as on CI, every new process would otherwise compile numpy, scipy, Pinocchio's Python ...
UV := $(BIN)/python -m uv pip install --quiet --compile-bytecode --python $(BIN)/python

$(BIN)/python:
	$(PYTHON) -m venv $(VENV)
	$(BIN)/python -m pip install --quiet uv

$(VENV)/.demo-installed: pyproject.toml | $(BIN)/python
	$(UV) -e ".[viz]"
	touch $@

$(VENV)/.test-installed: pyproject.toml | $(BIN)/python
	$(UV) -e ".[test,viz,physics]"
	touch $@

demo: $(VENV)/.demo-installed
	$(BIN)/wmm demo --out $(OUT)

lint: $(VENV)/.test-installed
	$(BIN)/ruff check .
	$(BIN)/ruff format --check .
	$(BIN)/mypy

# The HTML-animation test drives Debian's headless Chromium; install it when it is missing.
browser:
	@command -v chromium >/dev/null 2>&1 || { \
	  if [ "$$(id -u)" = 0 ]; then apt-get update -qq && apt-get install -y -qq chromium; \
	  else echo "chromium not found and not root: the browser test will skip (apt-get install chromium)"; fi; }

# Two workers: the suite's budget is 5 minutes on this project's 2-core machines.
# worksteal: a worker that runs out of tests takes some of the other's (the suite ends with a
# few long ones: the packaging test, Chromium, servers), so neither sits idle at the end.
# The project's own modules are compiled first, as the venv's are: the suite starts some
# hundred processes.
test: lint browser
	$(BIN)/python -m compileall -q wmm_pin controllers multi
	$(BIN)/python -m pytest -q -n 2 --dist worksteal

# The README's pictures: the paper's figures as the project draws them, and Meshcat views (the
# HTML animations the commands write, screenshot in headless Chromium at a time of clear motion):
# Scenario 2, a Panda on the mobile base drawing a circle, three Pandas carrying the plate, and
# PAL's TIAGo (example-robot-data's URDF) following a line.
IMG ?= docs/img
SHOT := $(BIN)/python -m wmm_pin.viz.screenshot --width 960 --height 540
figures: $(VENV)/.test-installed browser
	$(BIN)/wmm scenario 1 --plots $(IMG)/scenario_1
	$(BIN)/wmm scenario 2 --plots $(IMG)/scenario_2 --html $(OUT)/scenario_2.html
	$(SHOT) $(OUT)/scenario_2.html $(IMG)/meshcat_scenario_2.png --time 6
	$(BIN)/wmm track --arm panda --path circle --html $(OUT)/panda_circle.html
	$(SHOT) $(OUT)/panda_circle.html $(IMG)/meshcat_panda_circle.png --time 6
	$(BIN)/wmm team --robots 3 --payload plate --path s-curve --html $(OUT)/team_plate.html
	$(SHOT) $(OUT)/team_plate.html $(IMG)/meshcat_team_plate.png --time 8
	$(BIN)/wmm track --robot tiago --path line --html $(OUT)/tiago_line.html
	$(SHOT) $(OUT)/tiago_line.html $(IMG)/meshcat_tiago_line.png --time 12

clean:
	rm -rf $(OUT) .pytest_cache build dist *.egg-info

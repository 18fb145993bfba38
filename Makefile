# ACLM: `make demo` runs the engine-out demo, `make test` runs the whole test suite.
# Both set everything up from nothing (scripts/setup.sh is idempotent).
SHELL := /bin/bash
VENV := .venv
PY := $(VENV)/bin/python
ROS_ENV = eval "$$($(PY) -m aclm_msgs_json.ros_env --sh)"

.PHONY: setup test test-fast demo bench bench-ci lint chaos clean

setup:
	@./scripts/setup.sh

test: setup
	@$(ROS_ENV) && $(PY) -m pytest tests $(PYTEST_ARGS)

test-fast: setup
	@$(ROS_ENV) && $(PY) -m pytest tests -m "not slow" $(PYTEST_ARGS)

demo: setup
	@$(ROS_ENV) && $(PY) launch_scripts/aclm_demo $(DEMO_ARGS)

bench: setup
	@$(ROS_ENV) && ./scripts/bench.sh

chaos: setup
	@./scripts/chaos.sh

lint: setup
	@$(VENV)/bin/ruff check .

clean:
	rm -rf ros2_ws/build ros2_ws/install ros2_ws/log .pytest_cache

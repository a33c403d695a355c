# The two commands of the README: `make demo` (the main job) and `make test` (ruff, mypy, the test suite).
# Both create .venv (reusing packages the machine already has) and install what they need.
PY ?= python3
VENV ?= .venv
BIN := $(VENV)/bin
ROS1_DEBS := ros-core python3-rospy python3-rosbag python3-genmsg python3-genpy python3-roslz4 \
  python3-numpy python3-std-msgs python3-geometry-msgs python3-sensor-msgs python3-tf2-msgs \
  python3-rosgraph-msgs python3-actionlib-msgs python3-actionlib python3-message-filters python3-tf2-ros \
  python3-tf2-geometry-msgs python3-cv-bridge ros-std-msgs ros-geometry-msgs \
  ros-sensor-msgs ros-tf2-msgs ros-rosgraph-msgs ros-actionlib-msgs

.PHONY: setup demo test ros1-oracle web-deps lint bench clean

$(BIN)/hrc-bridge: setup.py
	$(PY) -m venv --system-site-packages $(VENV)
	$(BIN)/python -m pip install -q --disable-pip-version-check -e '.[test]'
	@touch $@

setup: $(BIN)/hrc-bridge

demo: setup
	$(BIN)/hrc-bridge demo $(ARGS)

# Debian's ROS 1 is the compatibility oracle of the test suite (never a dependency of hrc_bridge).
ros1-oracle:
	@/usr/bin/python3 -c 'import rospy, rosbag, genmsg, genpy, roslz4, actionlib, message_filters, tf2_ros, cv_bridge' 2>/dev/null \
	  || { [ "$$(id -u)" = 0 ] && apt-get update -qq && DEBIAN_FRONTEND=noninteractive \
	       apt-get install -y -qq --no-install-recommends $(ROS1_DEBS) >/dev/null; } \
	  || echo "ROS 1 oracle not installed (needs root): its interop tests will be skipped"

# Debian's Chromium and npm's roslib (in the project-local .cache/web) for the browser tests.
web-deps:
	@[ -x /usr/bin/chromium ] || { [ "$$(id -u)" = 0 ] && apt-get update -qq && DEBIAN_FRONTEND=noninteractive \
	       apt-get install -y -qq --no-install-recommends chromium >/dev/null; } \
	  || echo "chromium not installed (needs root): the browser tests will be skipped"
	@[ -f .cache/web/node_modules/roslib/build/roslib.min.js ] || { mkdir -p .cache/web && \
	  NODE_EXTRA_CA_CERTS=$${NODE_EXTRA_CA_CERTS:-/etc/ssl/certs/ca-certificates.crt} npm install \
	    --prefix .cache/web --no-audit --no-fund --silent --fetch-timeout=60000 --fetch-retries=1 \
	    roslib@1 >/dev/null; } \
	  || echo "npm roslib not installed: the roslibjs test will be skipped"

# The tests start `hrc-bridge` and the other console scripts from the project's environment only.
test: setup ros1-oracle web-deps
	$(BIN)/ruff check hrc_bridge tests bench
	$(BIN)/mypy
	PATH="$(abspath $(BIN)):$$PATH" $(BIN)/python -m pytest -n 2 $(ARGS) tests

lint: setup
	$(BIN)/ruff check hrc_bridge tests bench
	$(BIN)/mypy

bench: setup
	for b in bench/*.py; do $(BIN)/python $$b || exit 1; done

clean:
	rm -rf $(VENV) build *.egg-info

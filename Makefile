# interaction_lane_grid: the two commands that work on a fresh Debian bookworm machine.
#   make demo   install what is needed, build, run the main job on the embedded default scenario
#   make test   install, build, run every gtest and rostest; ends with "N passed, N failed"
.PHONY: all deps build test demo bench snapshot fuzz soak clean format

all: build

deps:
	@scripts/install_deps.sh

build: deps
	@scripts/build.sh

test: deps
	@scripts/run_tests.sh

demo: build
	@scripts/demo.sh

bench: build
	@scripts/bench.sh

# The stack fed in a loop at 2x and 5x the sensor rate for SOAK_SECONDS (default 600): memory, rates, drops,
# latency; fails on growth over 5 %, a drop at 2x or a dead nodelet. Not part of make test (docs/soak.md).
soak: build
	@scripts/soak.sh

# Pictures of the four-panel view under Xvfb, one per case-study scenario, into docs/snapshots/. The
# T-intersection is taken 5 s into its bag, the scene test/unit/snapshot_ros_test.cpp checks.
snapshot: build
	@SNAPSHOT_BAG_TIME=5 scripts/snapshot.sh t_intersection builtin:t_intersection 1013 60
	@scripts/snapshot.sh overtaking_stopped builtin:overtaking 2015
	@scripts/snapshot.sh overtaking_moving builtin:overtaking 2015
	@scripts/snapshot.sh roundabout builtin:roundabout 3032

# libFuzzer targets and the core's unit tests under ASan + UBSan (clang, build/fuzz): FUZZ_SECONDS (default 300) per
# target; found inputs go to test/fuzz/regressions/, which make test replays. See README "Fuzzing".
fuzz:
	@scripts/fuzz.sh

format:
	@find include src test bench -name '*.hpp' -o -name '*.cpp' -o -name '*.h' | xargs clang-format -i

clean:
	rm -rf build

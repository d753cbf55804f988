# ALANDR: one-command set-up, build, tests and demos. See README.md.
SHELL := /bin/bash
WS := $(CURDIR)/.ws
PY := /usr/bin/python3
CATKIN_ARGS := -DCMAKE_BUILD_TYPE=Release -DPYTHON_EXECUTABLE=$(PY) -DCATKIN_ENABLE_TESTING=ON
JOBS ?= 2
SIM_SECONDS ?= 30

.PHONY: all deps build test lint sim deliver clean

all: build

deps:
	bash tools/install_deps.sh

build:
	bash tools/link_workspace.sh $(WS)
	cd $(WS) && catkin_make -j$(JOBS) $(CATKIN_ARGS)

# Every gtest, pytest and rostest, and lint; the last line is "N passed, N failed".
test: deps build
	bash tools/run_tests.sh

lint:
	$(PY) tools/lint.py

# The simulator alone, headless, for SIM_SECONDS of sim time.
sim: deps build
	source $(WS)/devel/setup.bash && tools/with_free_master.sh \
	  roslaunch alandr sim.launch duration:=$(SIM_SECONDS) rate:=0

# One whole delivery in scene1 (rate 3, recorded), then output/deliver/: summary.json, PNGs, rviz.png.
# A previous output/deliver/ is kept as output/deliver-<date-time>/. The report is made even when the delivery fails; the exit status is 0 only when the block was delivered.
deliver: deps build
	[ ! -d output/deliver ] || mv output/deliver output/deliver-$$(date +%Y%m%d-%H%M%S)
	mkdir -p output/deliver
	source $(WS)/devel/setup.bash && \
	  tools/with_free_master.sh roslaunch alandr deliver.launch rate:=3 record:=true \
	    bag:=$(CURDIR)/output/deliver/deliver.bag result_file:=$(CURDIR)/output/deliver/result.json; \
	  rosrun alandr deliver_report --dir $(CURDIR)/output/deliver

clean:
	rm -rf $(WS) output

# SPDX-License-Identifier: GPL-3.0-or-later
# `make stress`: a 10M-triangle build and 100M rays (minutes, GBs): not part of `make test`.
STRESS_TRIANGLES ?= 10000000
STRESS_RAYS ?= 100000000
STRESS_OUT ?= bench/results/stress.md
STRESS_RAY_SECONDS ?= 0
STRESS_RAY_KIND ?= random

.PHONY: stress
stress: setup
	$(VPY) tests/stress/stress_run.py --triangles $(STRESS_TRIANGLES) --rays $(STRESS_RAYS) --out $(STRESS_OUT) --ray-seconds $(STRESS_RAY_SECONDS) --ray-kind $(STRESS_RAY_KIND)

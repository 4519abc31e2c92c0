# seamctl top-level build. `make help` lists the targets.
# The README explains the layout; every target below is reachable from it.

CC      ?= gcc
PYTHON  ?= python3
BUILD   := build
VENV    := .venv

CSTD    := -std=c99 -pedantic
WARN    := -Wall -Wextra -Werror -Wconversion -Wsign-conversion -Wdouble-promotion \
           -Wshadow -Wstrict-prototypes -Wmissing-prototypes -Wcast-qual -Wundef \
           -Wvla -Wpointer-arith -Wwrite-strings -Wformat=2
INC     := -Iinclude
OPT     := -O2
SAN     := -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer
# `make V=1` prints every command; by default one short line per file.
ifeq ($(V),1)
Q :=
else
Q := @
endif

CORE_SRC := $(sort $(wildcard src/core/*.c))
CORE_HDR := $(sort $(wildcard include/seamctl/*.h))
UNIT_SRC := $(sort $(wildcard tests/unit/test_*.c))
UNIT_COMMON := $(filter-out $(UNIT_SRC),$(wildcard tests/unit/*.c))
UNIT_HDR := $(wildcard tests/unit/*.h)

# ---- core libraries ---------------------------------------------------------
# libseamctl.a / .so: double precision; libseamctl_f.a: float (firmware scalar).
LIB_D_OBJ := $(patsubst src/core/%.c,$(BUILD)/obj/d/%.o,$(CORE_SRC))
LIB_F_OBJ := $(patsubst src/core/%.c,$(BUILD)/obj/f/%.o,$(CORE_SRC))
LIB_S_OBJ := $(patsubst src/core/%.c,$(BUILD)/obj/pic/%.o,$(CORE_SRC))

.PHONY: all help setup test test-c test-py check-core-symbols bench demo clean distclean compile_commands.json

# Components outside the core add themselves through a fragment of their own
# (src/*/module.mk, sim/module.mk), appending to these lists:
#   ALL_TARGETS    files built by `make`
#   TEST_TARGETS   phony targets that `make test` runs after the core's tests
#   BENCH_TARGETS  phony targets that `make bench` runs after the core's
ALL_TARGETS :=
TEST_TARGETS :=
BENCH_TARGETS :=
include $(sort $(wildcard src/*/module.mk)) $(wildcard sim/module.mk bench/module.mk)

all: $(BUILD)/lib/libseamctl.a $(BUILD)/lib/libseamctl_f.a $(BUILD)/lib/libseamctl.so python $(ALL_TARGETS)

help:
	@echo "make            build the core libraries and install the Python tools into $(VENV)"
	@echo "make test       set up, then run every test (C unit tests at both precisions"
	@echo "                under sanitizers, core symbol check, pytest + hypothesis)"
	@echo "make bench      benchmarks -> $(BUILD)/bench/results.json"
	@echo "make demo       the main job (the closed loop; see README)"
	@echo "make setup      install system packages and the .venv only"
	@echo "make clean      remove $(BUILD)/"

$(BUILD)/obj/d/%.o: src/core/%.c $(CORE_HDR)
	@mkdir -p $(@D)
	@echo "  CC      $@"
	$(Q)$(CC) $(CSTD) $(WARN) $(OPT) $(INC) -c $< -o $@
$(BUILD)/obj/f/%.o: src/core/%.c $(CORE_HDR)
	@mkdir -p $(@D)
	@echo "  CC      $@"
	$(Q)$(CC) $(CSTD) $(WARN) $(OPT) $(INC) -DSC_REAL_FLOAT -c $< -o $@
$(BUILD)/obj/pic/%.o: src/core/%.c $(CORE_HDR)
	@mkdir -p $(@D)
	@echo "  CC      $@"
	$(Q)$(CC) $(CSTD) $(WARN) $(OPT) $(INC) -fPIC -c $< -o $@

$(BUILD)/lib/libseamctl.a: $(LIB_D_OBJ)
	@mkdir -p $(@D)
	rm -f $@ && ar rcs $@ $^
$(BUILD)/lib/libseamctl_f.a: $(LIB_F_OBJ)
	@mkdir -p $(@D)
	rm -f $@ && ar rcs $@ $^
$(BUILD)/lib/libseamctl.so: $(LIB_S_OBJ)
	@mkdir -p $(@D)
	$(CC) -shared -o $@ $^ -lm

# ---- set-up: system packages and the Python virtual environment -------------
$(BUILD)/.setup-system: scripts/setup-system.sh
	@mkdir -p $(@D)
	bash scripts/setup-system.sh
	@touch $@

$(VENV)/.installed: tools/pyproject.toml $(BUILD)/.setup-system
	test -x $(VENV)/bin/python || $(PYTHON) -m venv $(VENV)
	$(VENV)/bin/python -m pip install --quiet --upgrade pip
	$(VENV)/bin/python -m pip install --quiet -e 'tools[test]'
	@touch $@

setup: $(BUILD)/.setup-system $(VENV)/.installed

.PHONY: python
python: $(VENV)/.installed $(BUILD)/lib/libseamctl.so

# ---- tests -----------------------------------------------------------------
# Each precision gets its own sanitized build of the core and of every test.
define unit_rules
$(BUILD)/test-$(1)/core/%.o: src/core/%.c $(CORE_HDR)
	@mkdir -p $$(@D)
	@echo "  CC      $$@"
	$(Q)$(CC) $(CSTD) $(WARN) -O1 -g $(SAN) $(INC) $(2) -c $$< -o $$@
$(BUILD)/test-$(1)/%: tests/unit/%.c $(UNIT_COMMON) $(UNIT_HDR) $(patsubst src/core/%.c,$(BUILD)/test-$(1)/core/%.o,$(CORE_SRC))
	@mkdir -p $$(@D)
	@echo "  LD      $$@"
	$(Q)$(CC) $(CSTD) $(WARN) -Wno-missing-prototypes -O1 -g $(SAN) $(INC) -Itests/unit $(2) \
	  $$< $(UNIT_COMMON) $(patsubst src/core/%.c,$(BUILD)/test-$(1)/core/%.o,$(CORE_SRC)) -lcmocka -lm -o $$@
endef
$(eval $(call unit_rules,d,))
$(eval $(call unit_rules,f,-DSC_REAL_FLOAT))

UNIT_D := $(patsubst tests/unit/%.c,$(BUILD)/test-d/%,$(UNIT_SRC))
UNIT_F := $(patsubst tests/unit/%.c,$(BUILD)/test-f/%,$(UNIT_SRC))

# Runs every binary, then fails if any failed (so one failure hides no other).
test-c: $(BUILD)/.setup-system $(UNIT_D) $(UNIT_F)
	@fail=0; for t in $(UNIT_D) $(UNIT_F); do echo "== $$t"; $$t || fail=1; done; exit $$fail

# keep the sanitized core objects between runs
.SECONDARY:

check-core-symbols: $(BUILD)/lib/libseamctl.a $(BUILD)/lib/libseamctl_f.a
	bash scripts/check-core-symbols.sh $^

test-py: python
	$(VENV)/bin/python -m pytest -q tests/py

test: setup
	$(MAKE) test-c
	$(MAKE) check-core-symbols
	$(MAKE) test-py
	@set -e; for t in $(TEST_TARGETS); do $(MAKE) $$t; done

# ---- benchmarks ------------------------------------------------------------
bench: setup $(BUILD)/lib/libseamctl.a
	bash bench/run.sh
	@set -e; for t in $(BENCH_TARGETS); do $(MAKE) $$t; done

# ---- bus runner: vcan0 natively or in a QEMU microVM (tools/vbus) --------------
.PHONY: vbus-check vbus-image test-vbus vbus-bench
vbus-check:
	tools/vbus/vbus --check
vbus-image:
	$(PYTHON) tools/vbus/mkimage.py
test-vbus: $(VENV)/.installed
	$(VENV)/bin/python -m pytest -q tests/vbus
vbus-bench:
	tools/vbus/bootbench -n 7
TEST_TARGETS += test-vbus

# ---- Python tools (tools/seamctl: log, decode, plot, run, status, API) --------
.PHONY: test-tools test-tools-vcan
test-tools: python
	$(VENV)/bin/python -m pytest -q tests/tools
# the same over a real vcan0, with the simulator and the controller (one boot)
test-tools-vcan: python $(ALL_TARGETS)
	tools/vbus/vbus --timeout 900 -- $(VENV)/bin/python -m pytest -q tests/tools -k vcan
TEST_TARGETS += test-tools test-tools-vcan

# ---- demo ------------------------------------------------------------------
# The closed loop on a live vcan0 (tools/vbus): simulator (V-groove), controller,
# candump logger and a python-can task: approach, slide 0.2 m at 20 mm/s pressing
# 10 N per contact, retract. Writes build/demo/ (summary.json, bus.log, plots).
demo: setup all
	$(VENV)/bin/python tools/demo/run_demo.py

# The acceptance scenarios of docs/demo.md: every scene, the faults and a new
# user's scenes in closed loop on vcan0 (about 5 minutes under emulation).
.PHONY: test-integration
test-integration: setup all
	$(VENV)/bin/python -m pytest -q tests/integration
TEST_TARGETS += test-integration

compile_commands.json:
	$(PYTHON) scripts/compile_commands.py $(CC) "$(CSTD) $(WARN) $(OPT) $(INC)" $(CORE_SRC) > $@

clean:
	rm -rf $(BUILD)

distclean: clean
	rm -rf $(VENV) compile_commands.json

# seamctl top-level build. `make help` lists every target.
#
# One Makefile and one fragment per component (src/*/module.mk, sim/module.mk,
# bench/module.mk), included below in dependency order: a fragment may use the
# variables of every fragment included before it (CTRL_LIB, PROTO_TEST_OBJ_d,
# UTIL_TEST_OBJ, SIM_TEST_OBJ, ...) and never names another component's object
# paths. Every object is compiled with -MMD -MP: it depends on the headers it
# really includes (the .d files next to the objects, included at the end).
#
# The core (src/core) is compiled five ways, each for a product or a check
# that needs exactly those flags:
#   build/obj/pic     -O2 -fPIC, double: libseamctl.a and libseamctl.so (one
#                     set of objects; -fno-semantic-interposition keeps the
#                     inlining of the non-PIC build)
#   build/obj/f       -O2, float (-DSC_REAL_FLOAT): libseamctl_f.a, the
#                     firmware's arithmetic on the host
#   build/test-d/core, build/test-f/core
#                     -O1 -g, ASan + UBSan, double and float: every C test
#   build/target/obj  arm-none-eabi-gcc, Cortex-M4F (src/target/module.mk)
# and once more from source by clang for the fuzzer (libFuzzer needs its own
# instrumentation; tests/fuzz/module.mk). The other components follow the same
# scheme (release, sanitized test; float where the firmware uses them).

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
DEPFLAGS := -MMD -MP
# the sanitized build of every test object and program
TEST_CFLAGS := $(CSTD) $(WARN) -O1 -g $(SAN) $(INC)
# the four builds of a component: release and sanitized test, double and float
VARIANT_CFLAGS_rel-d  := $(CSTD) $(WARN) $(OPT) $(INC)
VARIANT_CFLAGS_rel-f  := $(CSTD) $(WARN) $(OPT) $(INC) -DSC_REAL_FLOAT
VARIANT_CFLAGS_test-d := $(TEST_CFLAGS)
VARIANT_CFLAGS_test-f := $(TEST_CFLAGS) -DSC_REAL_FLOAT
# test programs: their own functions need no prototypes
TEST_PROG_CFLAGS := $(TEST_CFLAGS) -Wno-missing-prototypes
# `make V=1` prints every command; by default one short line per file.
ifeq ($(V),1)
Q :=
else
Q := @
endif

# $(call compile_rule,OBJ_DIR,SRC_DIR,FLAGS): OBJ_DIR/NAME.o from SRC_DIR/NAME.c
define compile_rule
$(1)/%.o: $(2)/%.c
	@mkdir -p $$(@D)
	@echo "  CC      $$@"
	$$(Q)$$(CC) $(3) $$(DEPFLAGS) -c $$< -o $$@
endef

# $(call run_all,NAME,COMMANDS,PREFIX): runs PREFIX COMMAND for every command,
# even after a failure, then names every one that failed and fails.
define run_all
fail=; n=0; for t in $(2); do n=$$((n + 1)); echo "== $$t"; s0=$$(date +%s); \
  $(3) $$t || fail="$$fail $$t"; echo "== $$t: $$(( $$(date +%s) - s0 )) s"; done; \
  if [ -n "$$fail" ]; then echo "$(1): FAILED:$$fail" >&2; exit 1; fi; \
  echo "$(1): all $$n passed"
endef

# $(call archive,LIB,OBJS)
define archive
$(1): $(2)
	@mkdir -p $$(@D)
	rm -f $$@ && ar rcs $$@ $$^
endef

CORE_SRC := $(sort $(wildcard src/core/*.c))
UNIT_SRC := $(sort $(wildcard tests/unit/test_*.c))
UNIT_COMMON := $(filter-out $(UNIT_SRC),$(wildcard tests/unit/*.c))

## all                   (plain `make`) the libraries, programs and the Python tools (.venv)
## help                  this list
## setup                 install missing system packages and the .venv only
## test                  every suite below, then one line naming each one that failed
## test-c                C unit tests of the core, double and float, ASan + UBSan
## check-core-symbols    the core links to nothing but math.h and memset/memcpy
## test-py               pytest + hypothesis through the Python binding, CLI tests
## check-help            `make help` names every phony target (scripts/check-help.sh)
## bench                 benchmarks -> build/bench/results.json (docs/performance.md)
## demo                  the closed-loop demo on vcan0 (docs/demo.md)
## test-integration      acceptance scenarios on vcan0, about 5 minutes
## vbus-check            which bus path tools/vbus takes
## vbus-image            build the microVM image of tools/vbus
## test-vbus             the tests of tools/vbus
## vbus-bench            boot time of the microVM
## test-tools            the Python tools over python-can's virtual bus
## test-tools-vcan       the same over vcan0, with the simulator and the controller
## python                the .venv and libseamctl.so for the binding
## compile_commands.json for clangd / clang-tidy
## clean                 remove build/
## distclean             remove build/, .venv and compile_commands.json
.PHONY: all help setup test test-c test-py check-core-symbols check-help bench demo clean distclean \
        compile_commands.json python

# ---- core libraries ---------------------------------------------------------
CORE_OBJ   := $(patsubst src/core/%.c,$(BUILD)/obj/pic/%.o,$(CORE_SRC))
CORE_OBJ_F := $(patsubst src/core/%.c,$(BUILD)/obj/f/%.o,$(CORE_SRC))
CORE_LIB   := $(BUILD)/lib/libseamctl.a
CORE_LIB_F := $(BUILD)/lib/libseamctl_f.a
CORE_SO    := $(BUILD)/lib/libseamctl.so
# the sanitized objects of the tests, per precision (d, f)
CORE_TEST_OBJ_d := $(patsubst src/core/%.c,$(BUILD)/test-d/core/%.o,$(CORE_SRC))
CORE_TEST_OBJ_f := $(patsubst src/core/%.c,$(BUILD)/test-f/core/%.o,$(CORE_SRC))

$(eval $(call compile_rule,$(BUILD)/obj/pic,src/core,$(CSTD) $(WARN) $(OPT) $(INC) -fPIC -fno-semantic-interposition))
$(eval $(call compile_rule,$(BUILD)/obj/f,src/core,$(VARIANT_CFLAGS_rel-f)))
$(eval $(call compile_rule,$(BUILD)/test-d/core,src/core,$(VARIANT_CFLAGS_test-d)))
$(eval $(call compile_rule,$(BUILD)/test-f/core,src/core,$(VARIANT_CFLAGS_test-f)))
$(eval $(call archive,$(CORE_LIB),$(CORE_OBJ)))
$(eval $(call archive,$(CORE_LIB_F),$(CORE_OBJ_F)))
$(CORE_SO): $(CORE_OBJ)
	@mkdir -p $(@D)
	$(CC) -shared -o $@ $^ -lm

# Components add themselves to these lists:
#   ALL_TARGETS    files built by `make`
#   TEST_TARGETS   phony targets that `make test` runs after the core's tests
#   BENCH_TARGETS  phony targets that `make bench` runs after the core's
ALL_TARGETS :=
TEST_TARGETS :=
BENCH_TARGETS :=
# in dependency order (see the top of this file)
MODULES := src/util/module.mk src/port/module.mk src/protocol/module.mk sim/module.mk src/ctrl/module.mk tests/fuzz/module.mk \
           src/app/module.mk src/target/module.mk bench/module.mk
include $(MODULES)

all: $(CORE_LIB) $(CORE_LIB_F) $(CORE_SO) python $(ALL_TARGETS)

help:
	@sed -n 's/^## //p' $(firstword $(MAKEFILE_LIST)) $(MODULES)

check-help:
	bash scripts/check-help.sh $(MAKE)

# ---- set-up: system packages and the Python virtual environment -------------
# scripts/setup-system.sh holds every package list; `make setup` installs all
# groups, the firmware and the peers benchmark ask for theirs alone.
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

python: $(VENV)/.installed $(CORE_SO) $(BUILD)/mplconfig/.ready

# Matplotlib's font cache, built once on the host in the work tree: the
# microVM of tools/vbus (which carries this environment over) has no writable
# ~/.config and would rebuild it on every boot, minutes under emulation
# (every `python -m cantools ...` imports matplotlib).
export MPLCONFIGDIR ?= $(abspath $(BUILD))/mplconfig
$(BUILD)/mplconfig/.ready: $(VENV)/.installed
	@mkdir -p $(@D)
	@$(VENV)/bin/python -c 'import importlib.util as u; u.find_spec("matplotlib") and __import__("matplotlib.font_manager")'
	@touch $@

# ---- tests -----------------------------------------------------------------
# Each precision gets its own sanitized build of the core and of every test.
$(eval $(call compile_rule,$(BUILD)/tests/unit/obj-d,tests/unit,$(TEST_PROG_CFLAGS) -Itests/unit))
$(eval $(call compile_rule,$(BUILD)/tests/unit/obj-f,tests/unit,$(TEST_PROG_CFLAGS) -Itests/unit -DSC_REAL_FLOAT))
define unit_rules
$(BUILD)/test-$(1)/%: $(BUILD)/tests/unit/obj-$(1)/%.o $(patsubst tests/unit/%.c,$(BUILD)/tests/unit/obj-$(1)/%.o,$(UNIT_COMMON)) \
                      $(CORE_TEST_OBJ_$(1))
	@mkdir -p $$(@D)
	@echo "  LD      $$@"
	$(Q)$(CC) $(SAN) $$^ -lcmocka -lm -o $$@
endef
$(eval $(call unit_rules,d))
$(eval $(call unit_rules,f))

UNIT_D := $(patsubst tests/unit/%.c,$(BUILD)/test-d/%,$(UNIT_SRC))
UNIT_F := $(patsubst tests/unit/%.c,$(BUILD)/test-f/%,$(UNIT_SRC))

test-c: $(BUILD)/.setup-system $(UNIT_D) $(UNIT_F)
	@$(call run_all,test-c,$(UNIT_D) $(UNIT_F))

# keep the sanitized objects between runs
.SECONDARY:

# $(call check_symbols,NAME,ALLOWED,FILES): scripts/check-symbols.sh
check_symbols = bash scripts/check-symbols.sh $(1) '$(2)' $(3)
check-core-symbols: $(CORE_LIB) $(CORE_LIB_F)
	$(call check_symbols,check-core-symbols,sqrtf? fabsf? atan2f? sinf? cosf? sincosf? memset memcpy,$^)

test-py: python
	$(VENV)/bin/python -m pytest -q tests/py

# Every suite runs, even after a failure; the last line names the failed ones.
# (`make -n test` lists every suite's commands.)
TEST_SUITES = test-c check-core-symbols test-py check-help $(TEST_TARGETS)
test: setup
	@$(call run_all,make test,$(TEST_SUITES),$(MAKE) --no-print-directory)

# ---- benchmarks ------------------------------------------------------------
bench: setup $(CORE_LIB)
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
# (the closed loop's logs are decoded and plotted on the host afterwards: minutes in the VM)
VCAN_ARTIFACTS := $(BUILD)/tools-vcan
test-tools-vcan: python $(ALL_TARGETS)
	rm -rf $(VCAN_ARTIFACTS)
	tools/vbus/vbus --timeout 900 -- env SEAMCTL_VCAN_ARTIFACTS=$(VCAN_ARTIFACTS) SEAMCTL_VCAN_ANALYSE_ON_HOST=1 \
	  $(VENV)/bin/python -m pytest -q --durations=8 tests/tools -k vcan
	SEAMCTL_VCAN_ARTIFACTS=$(VCAN_ARTIFACTS) $(VENV)/bin/python -m pytest -q tests/tools/test_closed_loop_artifacts.py
TEST_TARGETS += test-tools test-tools-vcan

## test-docs             the fast command blocks of README.md and docs/*.md, as written (the slow ones: test-integration)
.PHONY: test-docs
test-docs: python $(ALL_TARGETS)
	$(VENV)/bin/python -m pytest -q tests/docs
TEST_TARGETS += test-docs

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
	$(VENV)/bin/python -m pytest -q --durations=12 tests/integration
TEST_TARGETS += test-integration

compile_commands.json:
	$(PYTHON) scripts/compile_commands.py $(CC) "$(CSTD) $(WARN) $(OPT) $(INC)" $(CORE_SRC) > $@

clean:
	rm -rf $(BUILD)

distclean: clean
	rm -rf $(VENV) compile_commands.json

# the header dependencies written by -MMD (none before the first build)
-include $(shell find $(BUILD) -name '*.d' 2>/dev/null)

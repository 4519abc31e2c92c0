# ---- simulator (sim/): seamctl-sim, the simulated arm on the bus -----------
# ODE (libode-dev, double precision) linked dynamically, no drawstuff.
#   build/sim/seamctl-sim         the simulator process (see docs/scenes.md)
#   build/sim/seamctl-sim-bench   lockstep speed per scene (make bench-sim)
# Uses the protocol, port, kvconf and core variables (fragments included before).
# Exports:
#   SIM_REL_OBJ, SIM_TEST_OBJ     the simulator without main (release, sanitized)
#   SIM_DEP_LIBS                  the release libraries it links with
#   SIM_DEP_TEST_OBJ              their sanitized objects
#   ODE_CFLAGS, ODE_LIBS, SIM_POSIX
## test-sim              simulator tests (tests/sim/, ASan + UBSan) and its CLI checks
## smoke-sim             seamctl-sim on a live vcan0 against a python-can peer (tools/vbus)
## bench-sim             lockstep speed per scene -> build/bench/sim.json

ODE_CFLAGS := $(patsubst -I%,-isystem %,$(shell pkg-config --cflags ode 2>/dev/null))
ODE_LIBS   := $(or $(shell pkg-config --libs ode 2>/dev/null),-lode)

SIM_LIB_SRC := $(filter-out sim/main.c sim/bench.c,$(sort $(wildcard sim/*.c)))
SIM_CFLAGS := $(CSTD) $(WARN) $(INC) $(ODE_CFLAGS)
# main.c and bench.c use POSIX (clock_nanosleep, sigaction)
SIM_POSIX := -D_POSIX_C_SOURCE=200809L

SIM_REL_OBJ  := $(patsubst sim/%.c,$(BUILD)/sim/rel/%.o,$(SIM_LIB_SRC))
SIM_TEST_OBJ := $(patsubst sim/%.c,$(BUILD)/sim/test/%.o,$(SIM_LIB_SRC))
SIM_DEP_LIBS := $(PROTO_LIB) $(PORT_LIB) $(UTIL_LIB) $(CORE_LIB)
SIM_DEP_TEST_OBJ := $(PROTO_TEST_OBJ_d) $(PORT_TEST_OBJ) $(UTIL_TEST_OBJ) $(CORE_TEST_OBJ_d)

$(eval $(call compile_rule,$(BUILD)/sim/rel,sim,$(SIM_CFLAGS) $(OPT) $(SIM_POSIX)))
$(eval $(call compile_rule,$(BUILD)/sim/test,sim,$(SIM_CFLAGS) -O1 -g $(SAN) $(SIM_POSIX)))

SIM_BIN   := $(BUILD)/sim/seamctl-sim
SIM_BENCH := $(BUILD)/sim/seamctl-sim-bench
$(SIM_BIN): $(BUILD)/sim/rel/main.o $(SIM_REL_OBJ) $(SIM_DEP_LIBS)
	@mkdir -p $(@D)
	$(CC) $(OPT) -o $@ $^ $(ODE_LIBS) -lm
$(SIM_BENCH): $(BUILD)/sim/rel/bench.o $(SIM_REL_OBJ) $(SIM_DEP_LIBS)
	@mkdir -p $(@D)
	$(CC) $(OPT) -o $@ $^ $(ODE_LIBS) -lm

# ---- tests -----------------------------------------------------------------
SIM_TEST_SRC := $(sort $(wildcard tests/sim/test_*.c))
SIM_TEST_COMMON := $(patsubst tests/sim/%.c,$(BUILD)/tests/sim/obj/%.o,$(filter-out $(SIM_TEST_SRC),$(wildcard tests/sim/*.c)))
SIM_TESTS := $(patsubst tests/sim/%.c,$(BUILD)/tests/sim/%,$(SIM_TEST_SRC))
$(eval $(call compile_rule,$(BUILD)/tests/sim/obj,tests/sim,$(SIM_CFLAGS) -Wno-missing-prototypes -O1 -g $(SAN) \
  $(SIM_POSIX) -Isim -Itests/sim))
$(BUILD)/tests/sim/%: $(BUILD)/tests/sim/obj/%.o $(SIM_TEST_COMMON) $(SIM_TEST_OBJ) $(SIM_DEP_TEST_OBJ)
	@mkdir -p $(@D)
	$(CC) $(SAN) $^ -lcmocka $(ODE_LIBS) -lm -o $@

# a manual smoke run on a real vcan0 (through the microVM runner where the
# kernel has no SocketCAN): an independent python-can/cantools controller
.PHONY: smoke-sim
smoke-sim: $(SIM_BIN) $(VENV)/.installed
	tools/vbus/vbus --timeout 120 -- $(VENV)/bin/python tests/sim/vcan_smoke.py --sim $(SIM_BIN)

.PHONY: test-sim bench-sim
test-sim: $(BUILD)/.setup-system $(SIM_TESTS) $(SIM_BIN)
	@$(call run_all,test-sim,$(SIM_TESTS),SEAMCTL_ROOT=$(CURDIR))
	SEAMCTL_SIM=$(SIM_BIN) bash tests/sim/cli_test.sh

bench-sim: $(SIM_BENCH)
	@mkdir -p $(BUILD)/bench
	$(SIM_BENCH) --json $(BUILD)/bench/sim.json sim/scenes/*.scene

ALL_TARGETS += $(SIM_BIN) $(SIM_BENCH)
TEST_TARGETS += test-sim smoke-sim
BENCH_TARGETS += bench-sim

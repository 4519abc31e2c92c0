# ---- simulator (sim/): seamctl-sim, the simulated arm on the bus -----------
# ODE (libode-dev, double precision) linked dynamically, no drawstuff.
#   build/sim/seamctl-sim         the simulator process (see docs/scenes.md)
#   build/sim/seamctl-sim-bench   lockstep speed per scene (make bench-sim)
#   make test-sim                 tests/sim/ (cmocka, ASan + UBSan; ODE itself
#                                 is not instrumented but runs inside the
#                                 sanitized binaries) and the CLI checks
#   make smoke-sim                seamctl-sim on a live vcan0 (tools/vbus); part of make test
#
# This fragment is included before src/*/module.mk (sorted), so it names the
# protocol, port and kvconf objects by path rather than by their variables.

ODE_CFLAGS := $(patsubst -I%,-isystem %,$(shell pkg-config --cflags ode 2>/dev/null))
ODE_LIBS   := $(or $(shell pkg-config --libs ode 2>/dev/null),-lode)

SIM_LIB_SRC := sim/prng.c sim/surface.c sim/tool.c sim/scene.c sim/sensor.c sim/ik.c sim/world.c \
               sim/fault.c sim/bus.c sim/truth.c sim/script.c
SIM_HDR := $(wildcard sim/*.h) include/seamctl/kvconf.h include/seamctl/protocol.h include/seamctl/port.h \
           include/seamctl/port_loopback.h include/seamctl/port_socketcan.h include/seamctl/kinematics.h \
           include/seamctl/core.h
SIM_CFLAGS := $(CSTD) $(WARN) $(INC) $(ODE_CFLAGS)
# main.c and bench.c use POSIX (clock_nanosleep, sigaction)
SIM_POSIX := -D_POSIX_C_SOURCE=200809L

SIM_REL_OBJ  := $(patsubst sim/%.c,$(BUILD)/sim/rel/%.o,$(SIM_LIB_SRC))
SIM_TEST_OBJ := $(patsubst sim/%.c,$(BUILD)/sim/test/%.o,$(SIM_LIB_SRC))

# release libraries of the other components (their own fragments build them)
SIM_DEP_LIBS := $(BUILD)/lib/libseamctl_proto.a $(BUILD)/lib/libseamctl_port.a $(BUILD)/lib/libseamctl_util.a \
                $(BUILD)/lib/libseamctl.a
# their sanitized objects, for the test binaries
SIM_DEP_TEST_OBJ := $(BUILD)/proto/test-d/e2e.o $(BUILD)/proto/test-d/frames.o $(BUILD)/proto/test-d/seamctl_dbc.o \
                    $(BUILD)/port/test/can_fd_len.o $(BUILD)/port/test/loopback.o $(BUILD)/port/test/socketcan.o \
                    $(BUILD)/util/test/kvconf.o $(BUILD)/util/test/tool.o \
                    $(patsubst src/core/%.c,$(BUILD)/test-d/core/%.o,$(CORE_SRC))

$(BUILD)/sim/rel/%.o: sim/%.c $(SIM_HDR)
	@mkdir -p $(@D)
	$(CC) $(SIM_CFLAGS) $(OPT) $(SIM_POSIX) -c $< -o $@
$(BUILD)/sim/test/%.o: sim/%.c $(SIM_HDR)
	@mkdir -p $(@D)
	$(CC) $(SIM_CFLAGS) -O1 -g $(SAN) $(SIM_POSIX) -c $< -o $@

SIM_BIN   := $(BUILD)/sim/seamctl-sim
SIM_BENCH := $(BUILD)/sim/seamctl-sim-bench
$(SIM_BIN): $(BUILD)/sim/rel/main.o $(SIM_REL_OBJ) $(SIM_DEP_LIBS)
	@mkdir -p $(@D)
	$(CC) $(OPT) -o $@ $(BUILD)/sim/rel/main.o $(SIM_REL_OBJ) $(SIM_DEP_LIBS) $(ODE_LIBS) -lm
$(SIM_BENCH): $(BUILD)/sim/rel/bench.o $(SIM_REL_OBJ) $(SIM_DEP_LIBS)
	@mkdir -p $(@D)
	$(CC) $(OPT) -o $@ $(BUILD)/sim/rel/bench.o $(SIM_REL_OBJ) $(SIM_DEP_LIBS) $(ODE_LIBS) -lm

# ---- tests -----------------------------------------------------------------
SIM_TEST_SRC := $(sort $(wildcard tests/sim/test_*.c))
SIM_TEST_COMMON := $(filter-out $(SIM_TEST_SRC),$(wildcard tests/sim/*.c))
SIM_TESTS := $(patsubst tests/sim/%.c,$(BUILD)/tests/sim/%,$(SIM_TEST_SRC))
$(BUILD)/tests/sim/%: tests/sim/%.c $(SIM_TEST_COMMON) $(wildcard tests/sim/*.h) $(SIM_TEST_OBJ) $(SIM_DEP_TEST_OBJ)
	@mkdir -p $(@D)
	$(CC) $(SIM_CFLAGS) -Wno-missing-prototypes -O1 -g $(SAN) $(SIM_POSIX) -Isim -Itests/sim \
	  $< $(SIM_TEST_COMMON) $(SIM_TEST_OBJ) $(SIM_DEP_TEST_OBJ) -lcmocka $(ODE_LIBS) -lm -o $@

# a manual smoke run on a real vcan0 (through the microVM runner where the
# kernel has no SocketCAN): an independent python-can/cantools controller
.PHONY: smoke-sim
smoke-sim: $(SIM_BIN) $(VENV)/.installed
	tools/vbus/vbus --timeout 120 -- $(VENV)/bin/python tests/sim/vcan_smoke.py --sim $(SIM_BIN)

.PHONY: test-sim bench-sim
test-sim: $(BUILD)/.setup-system $(SIM_TESTS) $(SIM_BIN)
	@set -e; for t in $(SIM_TESTS); do echo "== $$t"; SEAMCTL_ROOT=$(CURDIR) $$t; done
	SEAMCTL_SIM=$(SIM_BIN) bash tests/sim/cli_test.sh

bench-sim: $(SIM_BENCH)
	@mkdir -p $(BUILD)/bench
	$(SIM_BENCH) --json $(BUILD)/bench/sim.json sim/scenes/*.scene

ALL_TARGETS += $(SIM_BIN) $(SIM_BENCH)
TEST_TARGETS += test-sim smoke-sim
BENCH_TARGETS += bench-sim

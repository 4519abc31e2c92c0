# ---- CAN port layer (src/port/, include/seamctl/port*.h) --------------------
# sc_can_fd_len, the in-process loopback pair and the Linux SocketCAN port.
# No sc_real inside, so one build serves both precisions.
# Exports:
#   PORT_LIB        build/lib/libseamctl_port.a, release build
#   PORT_TEST_OBJ   sanitized objects for test programs
# Tests (tests/port/test_{loopback,socketcan,socketcan_fake}.c) run under
# ASan + UBSan. test_socketcan's vcan part is skipped when the kernel has no
# AF_CAN or there is no interface $(SC_CAN_IF) (default vcan0);
# test_socketcan_fake replaces the socket system calls (ld --wrap) to reach
# the paths no vcan can (bus-off, full transmit queue, signals).
## test-port             port tests: loopback, SocketCAN (vcan0 if any), a fake kernel

PORT_SRC := $(sort $(wildcard src/port/*.c))
PORT_OBJ      := $(patsubst src/port/%.c,$(BUILD)/port/rel/%.o,$(PORT_SRC))
PORT_TEST_OBJ := $(patsubst src/port/%.c,$(BUILD)/port/test/%.o,$(PORT_SRC))
PORT_LIB := $(BUILD)/lib/libseamctl_port.a

$(eval $(call compile_rule,$(BUILD)/port/rel,src/port,$(VARIANT_CFLAGS_rel-d)))
$(eval $(call compile_rule,$(BUILD)/port/test,src/port,$(TEST_CFLAGS)))
$(eval $(call archive,$(PORT_LIB),$(PORT_OBJ)))

# ---- tests -----------------------------------------------------------------
# the core's sanitized status names (sc_status_name) for readable test output
PORT_TEST_CORE := $(filter %/status.o,$(CORE_TEST_OBJ_d))
PORT_TESTS := $(BUILD)/tests/port/test_loopback $(BUILD)/tests/port/test_socketcan \
              $(BUILD)/tests/port/test_socketcan_fake
$(eval $(call compile_rule,$(BUILD)/tests/port/obj,tests/port,$(TEST_PROG_CFLAGS) -D_GNU_SOURCE))

$(BUILD)/tests/port/test_loopback $(BUILD)/tests/port/test_socketcan: $(BUILD)/tests/port/%: \
    $(BUILD)/tests/port/obj/%.o $(PORT_TEST_OBJ) $(PORT_TEST_CORE)
	@mkdir -p $(@D)
	$(CC) $(SAN) $^ -lcmocka -lm -o $@
# the fake kernel: socketcan.o with the system calls below wrapped
PORT_WRAP := if_nametoindex socket ioctl setsockopt bind send recvmsg ppoll close
$(BUILD)/tests/port/test_socketcan_fake: $(BUILD)/tests/port/obj/test_socketcan_fake.o \
    $(filter %/socketcan.o %/can_fd_len.o,$(PORT_TEST_OBJ)) $(PORT_TEST_CORE)
	@mkdir -p $(@D)
	$(CC) $(SAN) $^ $(foreach f,$(PORT_WRAP),-Wl,--wrap=$(f)) -lcmocka -lm -o $@

SC_CAN_IF ?= vcan0
.PHONY: test-port
test-port: $(BUILD)/.setup-system $(PORT_TESTS)
	@$(call run_all,test-port,$(PORT_TESTS),SC_CAN_IF=$(SC_CAN_IF))

ALL_TARGETS += $(PORT_LIB)
TEST_TARGETS += test-port

# ---- controller process (src/app/) -------------------------------------------
# build/bin/seamctl-controller: the Linux process around the portable step:
#   seamctl-controller --can vcan0 --config config/vgroove.conf
# app.c is its loop (testable over the loopback port: tests/app/test_app.c);
# main.c parses the arguments, loads the configuration and opens SocketCAN.
# Uses CTRL_* (src/ctrl/module.mk, included before).
## test-app              the process loop over the loopback port, and its error paths (no SocketCAN needed)
## e2e-ctrl              simulator + controller + python-can task on a real vcan0 (tools/vbus)

APP_BIN := $(BUILD)/bin/seamctl-controller
APP_SRC := $(sort $(wildcard src/app/*.c))
APP_CFLAGS := -D_POSIX_C_SOURCE=200809L
$(eval $(call compile_rule,$(BUILD)/app/rel,src/app,$(VARIANT_CFLAGS_rel-d) $(APP_CFLAGS)))
$(eval $(call compile_rule,$(BUILD)/app/test,src/app,$(TEST_CFLAGS) $(APP_CFLAGS)))

APP_LIBS := $(CTRL_LIB) $(PROTO_LIB) $(PORT_LIB) $(UTIL_LIB) $(CORE_LIB)
$(APP_BIN): $(patsubst src/app/%.c,$(BUILD)/app/rel/%.o,$(APP_SRC)) $(APP_LIBS)
	@mkdir -p $(@D)
	$(CC) -o $@ $^ -lm

# ---- tests -------------------------------------------------------------------
# test_app: app.c's loop against the controller tests' plant (tests/ctrl/harness.c)
APP_TEST := $(BUILD)/tests/app/test_app
$(eval $(call compile_rule,$(BUILD)/tests/app/obj,tests/app,$(CTRL_TEST_CFLAGS) -Isrc/app))
$(APP_TEST): $(BUILD)/tests/app/obj/test_app.o $(BUILD)/app/test/app.o $(BUILD)/app/test/ctrl_log.o $(CTRL_TEST_SUPPORT_OBJ_d) $(CTRL_TEST_LINK_d)
	@mkdir -p $(@D)
	$(CC) $(SAN) $^ -lcmocka -lm -o $@

.PHONY: test-app
test-app: $(BUILD)/.setup-system $(APP_TEST) $(APP_BIN)
	@$(call run_all,test-app,$(APP_TEST) "bash tests/app/test_app_cli.sh $(APP_BIN)")

ALL_TARGETS += $(APP_BIN)
TEST_TARGETS += test-app

# end to end on a real vcan0 (the microVM runner where the kernel has no
# SocketCAN): seamctl-sim + seamctl-controller + a python-can task script.
# Part of `make test` (about 40 s under emulation).
.PHONY: e2e-ctrl
e2e-ctrl: $(APP_BIN) $(SIM_BIN) $(VENV)/.installed
	tools/vbus/vbus --timeout 900 -- $(VENV)/bin/python tests/ctrl/vcan_e2e.py \
	  --sim $(SIM_BIN) --ctrl $(APP_BIN) --log $(BUILD)/ctrl-e2e.log
TEST_TARGETS += e2e-ctrl

# ---- controller (src/ctrl/, include/seamctl/controller.h) --------------------
# The portable controller step (every src/ctrl/*.c but config.c: no OS, no
# heap, no clock) and the key = value configuration reader (config.c, through
# kvconf). Private headers (src/ctrl/*.h) are found by -MMD.
# Link with the core, the protocol and, for config.c, kvconf; -lm.
# Exports:
#   CTRL_STEP_SRC, CTRL_SRC          the step's sources; the step and config.c
#   CTRL_LIB, CTRL_LIB_F             build/lib/libseamctl_ctrl{,_f}.a: double (host
#                                    controller) and float, -DSC_REAL_FLOAT (what
#                                    the firmware compiles)
#   CTRL_STEP_TEST_OBJ_d             the step's sanitized double objects
#   CTRL_TEST_SUPPORT_OBJ_d          tests/ctrl's plant harness and scenes (sanitized)
#   CTRL_TEST_LINK_d, _f             what a controller test links besides its own object
#   CTRL_TEST_CFLAGS                 the controller tests' compile flags
## test-ctrl             controller tests both precisions (ASan + UBSan), closed loop, symbols, configs, 30 s fuzz
## check-ctrl-symbols    the step uses nothing but the core, the protocol, math.h, memset/memcpy
## check-ctrl-configs    every shipped configuration loads and initialises a controller
## fuzz                  the libFuzzer target for FUZZ_TIME seconds (600)
## fuzz-ctrl-smoke       the same for FUZZ_SMOKE_TIME seconds (30; part of test-ctrl)

CTRL_STEP_SRC := $(filter-out src/ctrl/config.c,$(sort $(wildcard src/ctrl/*.c)))
CTRL_SRC      := $(CTRL_STEP_SRC) src/ctrl/config.c
$(foreach v,rel-d rel-f test-d test-f,\
  $(eval $(call compile_rule,$(BUILD)/ctrl/$(v),src/ctrl,$(VARIANT_CFLAGS_$(v)) -I$(PROTO_GEN)))\
  $(eval CTRL_OBJ_$(v) := $(patsubst src/ctrl/%.c,$(BUILD)/ctrl/$(v)/%.o,$(CTRL_SRC))))
$(CTRL_OBJ_rel-d) $(CTRL_OBJ_rel-f) $(CTRL_OBJ_test-d) $(CTRL_OBJ_test-f): | $(PROTO_GEN_HDR)
CTRL_STEP_OBJ_rel-d := $(filter-out %/config.o,$(CTRL_OBJ_rel-d))
CTRL_STEP_OBJ_rel-f := $(filter-out %/config.o,$(CTRL_OBJ_rel-f))
CTRL_STEP_TEST_OBJ_d := $(filter-out %/config.o,$(CTRL_OBJ_test-d))

CTRL_LIB   := $(BUILD)/lib/libseamctl_ctrl.a
CTRL_LIB_F := $(BUILD)/lib/libseamctl_ctrl_f.a
$(eval $(call archive,$(CTRL_LIB),$(CTRL_OBJ_rel-d)))
$(eval $(call archive,$(CTRL_LIB_F),$(CTRL_OBJ_rel-f)))

# ---- tests ------------------------------------------------------------------
# Both precisions, like the core: build/tests/ctrl/NAME (double) and
# build/tests/ctrl/f/NAME (float, -DSC_REAL_FLOAT: what the firmware runs).
CTRL_TEST_NAMES := test_controller test_faults test_config
CTRL_TEST_CFLAGS := $(TEST_PROG_CFLAGS) -Itests/ctrl -Itests/support -D_POSIX_C_SOURCE=200809L
$(eval $(call compile_rule,$(BUILD)/tests/ctrl/obj-d,tests/ctrl,$(CTRL_TEST_CFLAGS)))
$(eval $(call compile_rule,$(BUILD)/tests/ctrl/obj-f,tests/ctrl,$(CTRL_TEST_CFLAGS) -DSC_REAL_FLOAT))
# tests/support/: the task messages of every driver, the closed loop with the simulator
CL_CFLAGS := $(ODE_CFLAGS) -Isim
$(eval $(call compile_rule,$(BUILD)/tests/support/obj-d,tests/support,$(CTRL_TEST_CFLAGS) $(CL_CFLAGS)))
$(eval $(call compile_rule,$(BUILD)/tests/support/obj-f,tests/support,$(CTRL_TEST_CFLAGS) $(CL_CFLAGS) -DSC_REAL_FLOAT))
CTRL_TEST_SUPPORT_OBJ_d := $(BUILD)/tests/ctrl/obj-d/harness.o $(BUILD)/tests/ctrl/obj-d/scenes.o \
                           $(BUILD)/tests/support/obj-d/task_msg.o
CTRL_TEST_SUPPORT_OBJ_f := $(BUILD)/tests/ctrl/obj-f/harness.o $(BUILD)/tests/ctrl/obj-f/scenes.o \
                           $(BUILD)/tests/support/obj-f/task_msg.o
CTRL_TEST_LINK_d := $(CTRL_OBJ_test-d) $(PROTO_TEST_OBJ_d) $(PORT_TEST_OBJ) $(UTIL_TEST_OBJ) $(CORE_TEST_OBJ_d)
CTRL_TEST_LINK_f := $(CTRL_OBJ_test-f) $(PROTO_TEST_OBJ_f) $(PORT_TEST_OBJ) $(UTIL_TEST_OBJ) $(CORE_TEST_OBJ_f)
define ctrl_test_rules
$(BUILD)/tests/ctrl/$(2)%: $(BUILD)/tests/ctrl/obj-$(1)/%.o $(CTRL_TEST_SUPPORT_OBJ_$(1)) $(CTRL_TEST_LINK_$(1))
	@mkdir -p $$(@D)
	$(CC) $(SAN) $$^ -lcmocka -lm -o $$@
endef
$(eval $(call ctrl_test_rules,f,f/))
$(eval $(call ctrl_test_rules,d,))
CTRL_TESTS := $(addprefix $(BUILD)/tests/ctrl/,$(CTRL_TEST_NAMES)) $(addprefix $(BUILD)/tests/ctrl/f/,$(CTRL_TEST_NAMES))

# closed loop with the simulator (ODE) in one process over the loopback port,
# through the driver the benchmark's recorder uses too (tests/support/closed_loop.c)
$(eval $(call compile_rule,$(BUILD)/tests/ctrl/cl,tests/ctrl,$(CTRL_TEST_CFLAGS) $(CL_CFLAGS)))
CTRL_CLOSED_LOOP := $(BUILD)/tests/ctrl/test_closed_loop
$(CTRL_CLOSED_LOOP): $(BUILD)/tests/ctrl/cl/test_closed_loop.o $(BUILD)/tests/support/obj-d/closed_loop.o \
                     $(BUILD)/tests/support/obj-d/task_msg.o $(SIM_TEST_OBJ) $(CTRL_TEST_LINK_d)
	@mkdir -p $(@D)
	$(CC) $(SAN) $^ -lcmocka $(ODE_LIBS) -lm -o $@
CTRL_TESTS += $(CTRL_CLOSED_LOOP)

# the step objects may use the core, the protocol, math.h and memset/memcpy only
CTRL_ALLOWED := memset memcpy sqrtf? cosf? fabsf? roundf? floorf? \
                sc_(proto|e2e|kin|arm|force|general|motion|two_point|three_point|contact|twist|wrench|qr)_.*
.PHONY: test-ctrl check-ctrl-symbols check-ctrl-configs fuzz fuzz-ctrl-smoke
check-ctrl-symbols: $(CTRL_STEP_OBJ_rel-d) $(CTRL_STEP_OBJ_rel-f)
	$(call check_symbols,check-ctrl-symbols,$(CTRL_ALLOWED),$(CTRL_STEP_OBJ_rel-d))
	$(call check_symbols,check-ctrl-symbols,$(CTRL_ALLOWED),$(CTRL_STEP_OBJ_rel-f))

check-ctrl-configs: $(BUILD)/tests/ctrl/test_config
	@set -e; for c in config/*.conf; do $(BUILD)/tests/ctrl/test_config --check $$c; done

# ---- fuzzing (clang + libFuzzer) --------------------------------------------
# Everything the target needs is compiled from source with clang, so the
# gcc-built objects stay untouched.
FUZZ_CC   ?= clang
FUZZ_TIME ?= 600
FUZZ_SMOKE_TIME ?= 30
FUZZ_DIR  := $(BUILD)/fuzz
FUZZ_BIN  := $(FUZZ_DIR)/fuzz_ctrl
FUZZ_SEED := $(FUZZ_DIR)/seed
FUZZ_SRC  := tests/ctrl/fuzz_ctrl.c $(CTRL_STEP_SRC) $(CORE_SRC) $(PROTO_SRC) $(PROTO_GEN_SRC)
FUZZ_OBJ  := $(patsubst %.c,$(FUZZ_DIR)/obj/%.o,$(FUZZ_SRC))
FUZZ_CFLAGS := -std=c99 -g -O1 -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all
$(FUZZ_DIR)/obj/%.o: %.c | $(PROTO_GEN_HDR)
	@command -v $(FUZZ_CC) >/dev/null || { echo "fuzz: $(FUZZ_CC) not found (scripts/setup-system.sh)" >&2; exit 1; }
	@mkdir -p $(@D)
	$(FUZZ_CC) $(FUZZ_CFLAGS) $(INC) -Isrc/core -Isrc/ctrl -I$(PROTO_GEN) $(DEPFLAGS) -c $< -o $@
$(FUZZ_BIN): $(FUZZ_OBJ)
	$(FUZZ_CC) $(FUZZ_CFLAGS) $^ -lm -o $@
$(FUZZ_DIR)/fuzz_seed_gen: tests/ctrl/fuzz_seed_gen.c tests/ctrl/fuzz_ctrl.h
	@mkdir -p $(@D)
	$(CC) $(CSTD) $(WARN) -Wno-missing-prototypes -O1 $(INC) -D_POSIX_C_SOURCE=200809L $< -o $@
$(FUZZ_SEED)/.done: $(FUZZ_DIR)/fuzz_seed_gen
	@mkdir -p $(@D)
	$(FUZZ_DIR)/fuzz_seed_gen $(FUZZ_SEED)
	@touch $@
FUZZ_ARGS = -max_len=65536 -timeout=10 -rss_limit_mb=2048 -print_final_stats=1
fuzz: $(FUZZ_BIN) $(FUZZ_SEED)/.done
	@mkdir -p $(FUZZ_DIR)/corpus
	$(FUZZ_BIN) $(FUZZ_ARGS) -max_total_time=$(FUZZ_TIME) $(FUZZ_DIR)/corpus $(FUZZ_SEED)
fuzz-ctrl-smoke: $(FUZZ_BIN) $(FUZZ_SEED)/.done
	@mkdir -p $(FUZZ_DIR)/corpus
	$(FUZZ_BIN) $(FUZZ_ARGS) -max_total_time=$(FUZZ_SMOKE_TIME) $(FUZZ_DIR)/corpus $(FUZZ_SEED)

test-ctrl: $(BUILD)/.setup-system $(CTRL_TESTS) check-ctrl-symbols check-ctrl-configs $(CTRL_LIB_F)
	@$(call run_all,test-ctrl,$(CTRL_TESTS))
	$(MAKE) --no-print-directory fuzz-ctrl-smoke

ALL_TARGETS += $(CTRL_LIB) $(CTRL_LIB_F)
TEST_TARGETS += test-ctrl

# ---- host utilities (src/util/, include/seamctl/kvconf.h) -------------------
# kvconf: the key/value configuration parser of scene, tool and controller
# files; number: the checked number parser of kvconf and of the programs'
# options. Pure C99 (snprintf for messages, strtod for reals, no heap); only
# sc_kv_load() opens a file.
# Exports:
#   UTIL_LIB        build/lib/libseamctl_util.a, release build
#   UTIL_TEST_OBJ   sanitized (ASan + UBSan) objects for test programs
## test-util             kvconf and number-parser tests (tests/util/), ASan + UBSan

UTIL_SRC := $(sort $(wildcard src/util/*.c))
UTIL_OBJ      := $(patsubst src/util/%.c,$(BUILD)/util/rel/%.o,$(UTIL_SRC))
UTIL_TEST_OBJ := $(patsubst src/util/%.c,$(BUILD)/util/test/%.o,$(UTIL_SRC))
UTIL_LIB := $(BUILD)/lib/libseamctl_util.a

$(eval $(call compile_rule,$(BUILD)/util/rel,src/util,$(VARIANT_CFLAGS_rel-d)))
$(eval $(call compile_rule,$(BUILD)/util/test,src/util,$(TEST_CFLAGS)))
$(eval $(call archive,$(UTIL_LIB),$(UTIL_OBJ)))

# ---- tests -----------------------------------------------------------------
UTIL_TESTS := $(patsubst tests/util/%.c,$(BUILD)/tests/util/%,$(sort $(wildcard tests/util/test_*.c)))
$(eval $(call compile_rule,$(BUILD)/tests/util/obj,tests/util,$(TEST_PROG_CFLAGS) -D_POSIX_C_SOURCE=200809L))
$(BUILD)/tests/util/%: $(BUILD)/tests/util/obj/%.o $(UTIL_TEST_OBJ) $(CORE_TEST_OBJ_d)
	@mkdir -p $(@D)
	$(CC) $(SAN) $^ -lcmocka -lm -o $@

.PHONY: test-util
test-util: $(BUILD)/.setup-system $(UTIL_TESTS)
	@$(call run_all,test-util,$(UTIL_TESTS))

ALL_TARGETS += $(UTIL_LIB)
TEST_TARGETS += test-util

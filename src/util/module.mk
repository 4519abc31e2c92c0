# ---- host utilities (src/util/, include/seamctl/kvconf.h) -------------------
# kvconf: the key/value configuration parser of scene, tool and controller
# files. Pure C99 (snprintf for messages, strtod/strtol for numbers, no
# heap); only sc_kv_load() opens a file.
#   build/lib/libseamctl_util.a        release build
#   $(UTIL_TEST_OBJ)                   sanitized (ASan + UBSan) objects for test binaries
# Its tests are tests/sim/test_kvconf.c, run by `make test-sim` (sim/module.mk).

UTIL_SRC := src/util/kvconf.c src/util/tool.c src/util/proc.c
UTIL_HDR := include/seamctl/kvconf.h include/seamctl/core.h include/seamctl/tool.h include/seamctl/frame.h \
            include/seamctl/vec3.h include/seamctl/proc.h
UTIL_OBJ      := $(patsubst src/util/%.c,$(BUILD)/util/rel/%.o,$(UTIL_SRC))
UTIL_TEST_OBJ := $(patsubst src/util/%.c,$(BUILD)/util/test/%.o,$(UTIL_SRC))
UTIL_LIB := $(BUILD)/lib/libseamctl_util.a

$(BUILD)/util/rel/%.o: src/util/%.c $(UTIL_HDR)
	@mkdir -p $(@D)
	$(CC) $(CSTD) $(WARN) $(OPT) $(INC) -c $< -o $@
$(BUILD)/util/test/%.o: src/util/%.c $(UTIL_HDR)
	@mkdir -p $(@D)
	$(CC) $(CSTD) $(WARN) -O1 -g $(SAN) $(INC) -c $< -o $@

$(UTIL_LIB): $(UTIL_OBJ)
	@mkdir -p $(@D)
	rm -f $@ && ar rcs $@ $^

ALL_TARGETS += $(UTIL_LIB)

# ---- CAN FD protocol (src/protocol/, include/seamctl/protocol.h) ------------
# The wire format has one definition, src/protocol/seamctl.dbc. cantools (a
# dependency of tools/pyproject.toml, so in the .venv) turns it into
# build/gen/seamctl_dbc.[ch] (pack/unpack of raw signals); e2e.c and frames.c
# build the typed, range-checked, CRC-protected layer on top. gen_scale.py
# derives build/gen/seamctl_scale.h from it too: the constants of the float
# build's exact scaling without double (scale.h). Link with -lm (round).
# Exports:
#   PROTO_LIB, PROTO_LIB_F            build/lib/libseamctl_proto{,_f}.a: double
#                                     (host) and float, -DSC_REAL_FLOAT (firmware scalar)
#   PROTO_TEST_OBJ_d, PROTO_TEST_OBJ_f  sanitized objects for test programs
#   PROTO_SRC, PROTO_GEN, PROTO_GEN_SRC, PROTO_GEN_HDR  sources, generated code
## test-protocol         codec tests, both precisions, symbol check, cantools cross-check, vcan interop
## check-proto-symbols   the protocol library uses nothing but round, memset, memcpy
## busload               bus-load table of the DBC (scripts/busload.py)
## bench-protocol        encode/decode cost -> build/bench/protocol.json

PROTO_DBC := src/protocol/seamctl.dbc
PROTO_GEN := $(BUILD)/gen
PROTO_SRC := $(sort $(wildcard src/protocol/*.c))
PROTO_GEN_SRC := $(PROTO_GEN)/seamctl_dbc.c
PROTO_GEN_HDR := $(PROTO_GEN)/seamctl_dbc.h $(PROTO_GEN)/seamctl_scale.h

# The generated code changes only when the DBC does (the venv is order-only).
$(PROTO_GEN)/seamctl_dbc.c $(PROTO_GEN)/seamctl_dbc.h &: $(PROTO_DBC) | $(VENV)/.installed
	@mkdir -p $(PROTO_GEN)
	$(VENV)/bin/python -m cantools generate_c_source --use-round --database-name seamctl_dbc \
	  -o $(PROTO_GEN) $(PROTO_DBC)

# The float build's scaling constants, from the DBC through cantools' Python API.
$(PROTO_GEN)/seamctl_scale.h: $(PROTO_DBC) src/protocol/gen_scale.py | $(VENV)/.installed
	@mkdir -p $(PROTO_GEN)
	$(VENV)/bin/python src/protocol/gen_scale.py --out $@ $(PROTO_DBC)

# Four builds: release double/float, sanitized test double/float.
$(foreach v,rel-d rel-f test-d test-f,\
  $(eval $(call compile_rule,$(BUILD)/proto/$(v),src/protocol,$(VARIANT_CFLAGS_$(v)) -I$(PROTO_GEN)))\
  $(eval $(call compile_rule,$(BUILD)/proto/$(v),$(PROTO_GEN),$(VARIANT_CFLAGS_$(v)) -I$(PROTO_GEN)))\
  $(eval PROTO_OBJ_$(v) := $(patsubst src/protocol/%.c,$(BUILD)/proto/$(v)/%.o,$(PROTO_SRC)) \
                           $(BUILD)/proto/$(v)/seamctl_dbc.o))
PROTO_TEST_OBJ_d := $(PROTO_OBJ_test-d)
PROTO_TEST_OBJ_f := $(PROTO_OBJ_test-f)
# the generated headers exist before the first compile (later, the .d files know them)
$(PROTO_OBJ_rel-d) $(PROTO_OBJ_rel-f) $(PROTO_TEST_OBJ_d) $(PROTO_TEST_OBJ_f): | $(PROTO_GEN_HDR)

PROTO_LIB   := $(BUILD)/lib/libseamctl_proto.a
PROTO_LIB_F := $(BUILD)/lib/libseamctl_proto_f.a
$(eval $(call archive,$(PROTO_LIB),$(PROTO_OBJ_rel-d)))
$(eval $(call archive,$(PROTO_LIB_F),$(PROTO_OBJ_rel-f)))

# ---- tests -----------------------------------------------------------------
PROTO_TEST_NAMES := test_e2e test_frames test_cmac test_secoc
PROTO_STATUS_d := $(filter %/status.o,$(CORE_TEST_OBJ_d))
PROTO_STATUS_f := $(filter %/status.o,$(CORE_TEST_OBJ_f))
$(eval $(call compile_rule,$(BUILD)/tests/protocol/obj-d,tests/protocol,$(TEST_PROG_CFLAGS) -D_GNU_SOURCE \
  -Isrc/protocol -I$(PROTO_GEN)))
$(eval $(call compile_rule,$(BUILD)/tests/protocol/obj-f,tests/protocol,$(TEST_PROG_CFLAGS) -D_GNU_SOURCE \
  -Isrc/protocol -I$(PROTO_GEN) -DSC_REAL_FLOAT))
define proto_test_rules
$(BUILD)/tests/protocol/$(1)/%: $(BUILD)/tests/protocol/obj-$(1)/%.o $(PROTO_TEST_OBJ_$(1)) $(PORT_TEST_OBJ) $(PROTO_STATUS_$(1))
	@mkdir -p $$(@D)
	$(CC) $(SAN) $$^ -lcmocka -lm -o $$@
endef
$(foreach v,d f,$(eval $(call proto_test_rules,$(v))))
PROTO_TESTS := $(foreach v,d f,$(addprefix $(BUILD)/tests/protocol/$(v)/,$(PROTO_TEST_NAMES)))

# test_scale: the float build's scaling (scale.h) against cantools' double
# functions, signal by signal; one build (the routines do not depend on
# SC_REAL_FLOAT), -O2 with the sanitizers: it makes about 60 million comparisons.
PROTO_SCALE_TEST := $(BUILD)/tests/protocol/test_scale
$(BUILD)/tests/protocol/scale/test_scale.o: tests/protocol/test_scale.c | $(PROTO_GEN_HDR)
	@mkdir -p $(@D)
	$(CC) $(TEST_PROG_CFLAGS) -O2 -Isrc/protocol -I$(PROTO_GEN) $(DEPFLAGS) -c $< -o $@
$(PROTO_SCALE_TEST): $(BUILD)/tests/protocol/scale/test_scale.o $(filter %/seamctl_dbc.o,$(PROTO_TEST_OBJ_d))
	@mkdir -p $(@D)
	$(CC) $(SAN) $^ -lcmocka -lm -o $@
PROTO_TESTS += $(PROTO_SCALE_TEST)

# proto_codec: the C side of the pytest cross-check (stdin/stdout, and vcan);
# proto_codec_f the same over the float build (the firmware's codec), which
# the cross-check runs through too.
PROTO_CODEC   := $(BUILD)/tests/protocol/proto_codec
PROTO_CODEC_F := $(BUILD)/tests/protocol/proto_codec_f
define proto_codec_rule
$(1): $(BUILD)/tests/protocol/obj-$(2)/$(or $(3),proto_codec).o $(PROTO_TEST_OBJ_$(2)) $(PORT_TEST_OBJ) $(PROTO_STATUS_$(2))
	@mkdir -p $$(@D)
	$(CC) $(SAN) $$^ -lm -o $$@
endef
$(eval $(call proto_codec_rule,$(PROTO_CODEC),d))
$(eval $(call proto_codec_rule,$(PROTO_CODEC_F),f))
# cmac_codec: the C side of the AES-CMAC cross-check against Python's
# cryptography (test_cmac_cross.py); the MAC does not depend on sc_real.
PROTO_CMAC_CODEC := $(BUILD)/tests/protocol/cmac_codec
$(eval $(call proto_codec_rule,$(PROTO_CMAC_CODEC),d,cmac_codec))

.PHONY: test-protocol check-proto-symbols busload bench-protocol
check-proto-symbols: $(PROTO_LIB) $(PROTO_LIB_F)
	$(call check_symbols,check-proto-symbols,round memset memcpy,$^)

test-protocol: $(BUILD)/.setup-system $(PROTO_TESTS) $(PROTO_CODEC) $(PROTO_CODEC_F) $(PROTO_CMAC_CODEC) \
               check-proto-symbols
	@$(call run_all,test-protocol,$(PROTO_TESTS))
	SEAMCTL_PROTO_CODEC=$(PROTO_CODEC) SEAMCTL_PROTO_CODEC_F=$(PROTO_CODEC_F) SC_CAN_IF=$(SC_CAN_IF) \
	  SEAMCTL_CMAC_CODEC=$(PROTO_CMAC_CODEC) \
	  $(VENV)/bin/python -m pytest -q tests/protocol

busload: $(BUILD)/.proto-pydeps
	@mkdir -p $(BUILD)/protocol
	$(VENV)/bin/python scripts/busload.py $(PROTO_DBC) --json $(BUILD)/protocol/busload.json

PROTO_BENCH := $(BUILD)/bench/bench_protocol
$(BUILD)/bench/obj/bench_protocol.o: tests/protocol/bench_protocol.c
	@mkdir -p $(@D)
	$(CC) $(CSTD) $(WARN) -Wno-missing-prototypes $(OPT) $(INC) -D_POSIX_C_SOURCE=200809L $(DEPFLAGS) -c $< -o $@
$(PROTO_BENCH): $(BUILD)/bench/obj/bench_protocol.o $(PROTO_LIB)
	$(CC) $^ -lm -o $@
bench-protocol: $(PROTO_BENCH)
	$(PROTO_BENCH) $(BUILD)/bench/protocol.json

ALL_TARGETS += $(PROTO_LIB) $(PROTO_LIB_F)
TEST_TARGETS += test-protocol
BENCH_TARGETS += bench-protocol

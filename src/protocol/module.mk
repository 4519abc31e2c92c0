# ---- CAN FD protocol (src/protocol/, include/seamctl/protocol.h) ------------
# The wire format has one definition, src/protocol/seamctl.dbc. cantools turns
# it into build/gen/seamctl_dbc.[ch] (pack/unpack of raw signals); e2e.c and
# frames.c build the typed, range-checked, CRC-protected layer on top.
# gen_scale.py derives build/gen/seamctl_scale.h from it too: the constants
# of the float build's exact scaling without double (scale.h).
#   build/lib/libseamctl_proto.a     double (host: controller, simulator)
#   build/lib/libseamctl_proto_f.a   float, -DSC_REAL_FLOAT (firmware scalar)
# Link with -lm (round). Targets:
#   make test-protocol        cmocka tests at both precisions (ASan + UBSan),
#                             symbol check, pytest: cross-check against
#                             cantools, DBC checks, bus load, vcan interop
#   make check-proto-symbols  the protocol library uses nothing but math.h
#                             (round) and memset/memcpy
#   make busload              bus-load table of the DBC (scripts/busload.py)
#   make bench-protocol       encode/decode cost -> build/bench/protocol.json
# Uses PORT_* from src/port/module.mk (included first: the fragments are sorted).

PROTO_DBC := src/protocol/seamctl.dbc
PROTO_GEN := $(BUILD)/gen
PROTO_SRC := src/protocol/e2e.c src/protocol/frames.c
PROTO_HDR := include/seamctl/protocol.h include/seamctl/port.h include/seamctl/core.h \
             $(PROTO_GEN)/seamctl_dbc.h $(PROTO_GEN)/seamctl_scale.h src/protocol/scale.h

# cantools and python-can in the venv. TODO(lead): list both in
# tools/pyproject.toml; until then they are installed here, only if missing.
$(BUILD)/.proto-pydeps: $(VENV)/.installed
	@mkdir -p $(@D)
	$(VENV)/bin/python -c 'import cantools, can' 2>/dev/null || \
	  $(VENV)/bin/python -m pip install --quiet cantools python-can
	@touch $@

# The generated code changes only when the DBC does (the venv is order-only).
$(PROTO_GEN)/seamctl_dbc.c $(PROTO_GEN)/seamctl_dbc.h &: $(PROTO_DBC) | $(BUILD)/.proto-pydeps
	@mkdir -p $(PROTO_GEN)
	$(VENV)/bin/python -m cantools generate_c_source --use-round --database-name seamctl_dbc \
	  -o $(PROTO_GEN) $(PROTO_DBC)

# The float build's scaling constants, from the DBC through cantools' Python API.
$(PROTO_GEN)/seamctl_scale.h: $(PROTO_DBC) src/protocol/gen_scale.py | $(BUILD)/.proto-pydeps
	@mkdir -p $(PROTO_GEN)
	$(VENV)/bin/python src/protocol/gen_scale.py --out $@ $(PROTO_DBC)

# Four builds: release double/float, sanitized test double/float.
PROTO_CFLAGS_d      := $(OPT)
PROTO_CFLAGS_f      := $(OPT) -DSC_REAL_FLOAT
PROTO_CFLAGS_test-d := -O1 -g $(SAN)
PROTO_CFLAGS_test-f := -O1 -g $(SAN) -DSC_REAL_FLOAT
define proto_rules
$(BUILD)/proto/$(1)/%.o: src/protocol/%.c $(PROTO_HDR)
	@mkdir -p $$(@D)
	$(CC) $(CSTD) $(WARN) $$(PROTO_CFLAGS_$(1)) $(INC) -I$(PROTO_GEN) -c $$< -o $$@
$(BUILD)/proto/$(1)/seamctl_dbc.o: $(PROTO_GEN)/seamctl_dbc.c $(PROTO_GEN)/seamctl_dbc.h
	@mkdir -p $$(@D)
	$(CC) $(CSTD) $(WARN) $$(PROTO_CFLAGS_$(1)) -I$(PROTO_GEN) -c $$< -o $$@
PROTO_OBJ_$(1) := $(patsubst src/protocol/%.c,$(BUILD)/proto/$(1)/%.o,$(PROTO_SRC)) $(BUILD)/proto/$(1)/seamctl_dbc.o
endef
$(foreach v,d f test-d test-f,$(eval $(call proto_rules,$(v))))

PROTO_LIB   := $(BUILD)/lib/libseamctl_proto.a
PROTO_LIB_F := $(BUILD)/lib/libseamctl_proto_f.a
$(PROTO_LIB): $(PROTO_OBJ_d)
	@mkdir -p $(@D)
	rm -f $@ && ar rcs $@ $^
$(PROTO_LIB_F): $(PROTO_OBJ_f)
	@mkdir -p $(@D)
	rm -f $@ && ar rcs $@ $^

# ---- tests -----------------------------------------------------------------
PROTO_TEST_NAMES := test_e2e test_frames
PROTO_TEST_CFLAGS := $(CSTD) $(WARN) -Wno-missing-prototypes -O1 -g $(SAN) $(INC)
define proto_test_rules
$(BUILD)/tests/protocol/$(1)/%: tests/protocol/%.c $(PROTO_OBJ_test-$(1)) $(PORT_TEST_OBJ) $(BUILD)/test-$(1)/core/status.o $(PROTO_HDR) include/seamctl/port_loopback.h
	@mkdir -p $$(@D)
	$(CC) $(PROTO_TEST_CFLAGS) $(2) $$< $(PROTO_OBJ_test-$(1)) $(PORT_TEST_OBJ) $(BUILD)/test-$(1)/core/status.o -lcmocka -lm -o $$@
endef
$(eval $(call proto_test_rules,d,))
$(eval $(call proto_test_rules,f,-DSC_REAL_FLOAT))
PROTO_TESTS := $(foreach v,d f,$(addprefix $(BUILD)/tests/protocol/$(v)/,$(PROTO_TEST_NAMES)))

# test_scale: the float build's scaling (scale.h) against cantools' double
# functions, signal by signal; one build (the routines do not depend on
# SC_REAL_FLOAT), -O2 with the sanitizers: it makes about 60 million comparisons.
PROTO_SCALE_TEST := $(BUILD)/tests/protocol/test_scale
$(PROTO_SCALE_TEST): tests/protocol/test_scale.c $(BUILD)/proto/test-d/seamctl_dbc.o $(PROTO_HDR)
	@mkdir -p $(@D)
	$(CC) $(CSTD) $(WARN) -Wno-missing-prototypes -O2 -g $(SAN) $(INC) -Isrc/protocol -I$(PROTO_GEN) $< \
	  $(BUILD)/proto/test-d/seamctl_dbc.o -lcmocka -lm -o $@
PROTO_TESTS += $(PROTO_SCALE_TEST)

# proto_codec: the C side of the pytest cross-check (stdin/stdout, and vcan);
# proto_codec_f the same over the float build (the firmware's codec), which
# the cross-check runs through too.
PROTO_CODEC := $(BUILD)/tests/protocol/proto_codec
PROTO_CODEC_F := $(BUILD)/tests/protocol/proto_codec_f
$(PROTO_CODEC): tests/protocol/proto_codec.c $(PROTO_OBJ_test-d) $(PORT_TEST_OBJ) $(BUILD)/test-d/core/status.o $(PROTO_HDR) $(PORT_HDR)
	@mkdir -p $(@D)
	$(CC) $(PROTO_TEST_CFLAGS) -D_GNU_SOURCE $< $(PROTO_OBJ_test-d) $(PORT_TEST_OBJ) $(BUILD)/test-d/core/status.o -lm -o $@
$(PROTO_CODEC_F): tests/protocol/proto_codec.c $(PROTO_OBJ_test-f) $(PORT_TEST_OBJ) $(BUILD)/test-f/core/status.o $(PROTO_HDR) $(PORT_HDR)
	@mkdir -p $(@D)
	$(CC) $(PROTO_TEST_CFLAGS) -DSC_REAL_FLOAT -D_GNU_SOURCE $< $(PROTO_OBJ_test-f) $(PORT_TEST_OBJ) $(BUILD)/test-f/core/status.o -lm -o $@

.PHONY: test-protocol check-proto-symbols busload bench-protocol
check-proto-symbols: $(PROTO_LIB) $(PROTO_LIB_F)
	@set -e; bad=0; for lib in $^; do \
	  defined=$$(nm --defined-only --format=just-symbols $$lib | sort -u); \
	  syms=$$(comm -23 <(nm -u --format=just-symbols $$lib | sort -u) <(printf '%s\n' "$$defined")); \
	  for s in $$syms; do case $$s in round|memset|memcpy) ;; \
	    *) echo "check-proto-symbols: $$lib uses '$$s' (only round, memset, memcpy allowed)" >&2; bad=1;; esac; done; \
	  echo "check-proto-symbols: $$lib: external symbols: $$(echo $$syms)"; done; exit $$bad
check-proto-symbols: SHELL := /bin/bash

test-protocol: $(BUILD)/.setup-system $(BUILD)/.proto-pydeps $(PROTO_TESTS) $(PROTO_CODEC) $(PROTO_CODEC_F) check-proto-symbols
	@set -e; for t in $(PROTO_TESTS); do echo "== $$t"; $$t; done
	SEAMCTL_PROTO_CODEC=$(PROTO_CODEC) SEAMCTL_PROTO_CODEC_F=$(PROTO_CODEC_F) SC_CAN_IF=$(SC_CAN_IF) \
	  $(VENV)/bin/python -m pytest -q tests/protocol

busload: $(BUILD)/.proto-pydeps
	@mkdir -p $(BUILD)/protocol
	$(VENV)/bin/python scripts/busload.py $(PROTO_DBC) --json $(BUILD)/protocol/busload.json

PROTO_BENCH := $(BUILD)/bench/bench_protocol
$(PROTO_BENCH): tests/protocol/bench_protocol.c $(PROTO_LIB) $(PROTO_HDR)
	@mkdir -p $(@D)
	$(CC) $(CSTD) $(WARN) -Wno-missing-prototypes $(OPT) $(INC) -D_POSIX_C_SOURCE=200809L $< $(PROTO_LIB) -lm -o $@
bench-protocol: $(PROTO_BENCH)
	$(PROTO_BENCH) $(BUILD)/bench/protocol.json

ALL_TARGETS += $(PROTO_LIB) $(PROTO_LIB_F)
TEST_TARGETS += test-protocol
BENCH_TARGETS += bench-protocol

# ---- controller (src/ctrl/, include/seamctl/controller.h) --------------------
# The portable controller step (controller.c, params.c: no OS, no heap, no clock) and
# the key = value configuration reader (config.c, through kvconf).
#   build/lib/libseamctl_ctrl.a     double (host controller, tests)
#   build/lib/libseamctl_ctrl_f.a   float, -DSC_REAL_FLOAT (what the firmware compiles)
# Link with the core (libseamctl.a), the protocol (libseamctl_proto.a) and,
# for config.c, kvconf (libseamctl_util.a); -lm.
# Targets:
#   make test-ctrl            cmocka tests under ASan + UBSan (tests/ctrl/),
#                             symbol check, shipped configs, a 30 s fuzz run
#   make check-ctrl-symbols   controller.o uses nothing but the core, the
#                             protocol, math.h and memset/memcpy
#   make check-ctrl-params    controller.h's fields, docs/controller.md's key table and
#                             config/vgroove.conf agree with include/seamctl/ctrl_params.def
#   make fuzz                 the libFuzzer target for FUZZ_TIME seconds (600)
#   make bench-ctrl           cost of one step -> build/bench/ctrl.json
#
# This fragment is included before src/port, src/protocol and src/util
# (fragments are sorted), so their objects are named here by path, not
# through their variables (which are still empty at this point).

CTRL_SRC := src/ctrl/controller.c src/ctrl/params.c src/ctrl/config.c
CTRL_HDR := include/seamctl/controller.h include/seamctl/ctrl_params.def src/ctrl/ctrl_math.h $(CORE_HDR)
CTRL_OBJ_d    := $(patsubst src/ctrl/%.c,$(BUILD)/ctrl/d/%.o,$(CTRL_SRC))
CTRL_OBJ_f    := $(patsubst src/ctrl/%.c,$(BUILD)/ctrl/f/%.o,$(CTRL_SRC))
CTRL_OBJ_test := $(patsubst src/ctrl/%.c,$(BUILD)/ctrl/test/%.o,$(CTRL_SRC))
CTRL_LIB   := $(BUILD)/lib/libseamctl_ctrl.a
CTRL_LIB_F := $(BUILD)/lib/libseamctl_ctrl_f.a

# other components' artefacts, by path (see above)
CTRL_PROTO_LIB   := $(BUILD)/lib/libseamctl_proto.a
CTRL_UTIL_LIB    := $(BUILD)/lib/libseamctl_util.a
CTRL_PORT_LIB    := $(BUILD)/lib/libseamctl_port.a
CTRL_PROTO_TEST  := $(BUILD)/proto/test-d/e2e.o $(BUILD)/proto/test-d/frames.o $(BUILD)/proto/test-d/seamctl_dbc.o
CTRL_PORT_TEST   := $(BUILD)/port/test/can_fd_len.o $(BUILD)/port/test/loopback.o
CTRL_UTIL_TEST   := $(BUILD)/util/test/kvconf.o
CTRL_CORE_TEST   := $(patsubst src/core/%.c,$(BUILD)/test-d/core/%.o,$(CORE_SRC))

$(BUILD)/ctrl/d/%.o: src/ctrl/%.c $(CTRL_HDR)
	@mkdir -p $(@D)
	$(CC) $(CSTD) $(WARN) $(OPT) $(INC) -c $< -o $@
$(BUILD)/ctrl/f/%.o: src/ctrl/%.c $(CTRL_HDR)
	@mkdir -p $(@D)
	$(CC) $(CSTD) $(WARN) $(OPT) $(INC) -DSC_REAL_FLOAT -c $< -o $@
$(BUILD)/ctrl/test/%.o: src/ctrl/%.c $(CTRL_HDR)
	@mkdir -p $(@D)
	$(CC) $(CSTD) $(WARN) -O1 -g $(SAN) $(INC) -c $< -o $@

$(CTRL_LIB): $(CTRL_OBJ_d)
	@mkdir -p $(@D)
	rm -f $@ && ar rcs $@ $^
$(CTRL_LIB_F): $(CTRL_OBJ_f)
	@mkdir -p $(@D)
	rm -f $@ && ar rcs $@ $^

# ---- tests ------------------------------------------------------------------
# Both precisions, like the core: build/tests/ctrl/NAME (double) and
# build/tests/ctrl/f/NAME (float, -DSC_REAL_FLOAT: what the firmware runs).
CTRL_TEST_NAMES   := test_controller test_faults test_config test_params test_app
CTRL_TEST_NAMES_F := test_controller test_faults test_config test_params
CTRL_TEST_COMMON := tests/ctrl/harness.c tests/ctrl/scenes.c
CTRL_TEST_HDR := tests/ctrl/harness.h tests/ctrl/scenes.h
CTRL_TEST_CFLAGS := $(CSTD) $(WARN) -Wno-missing-prototypes -O1 -g $(SAN) $(INC) -Itests/ctrl -Isrc/app \
                    -D_POSIX_C_SOURCE=200809L
CTRL_OBJ_testf := $(patsubst src/ctrl/%.c,$(BUILD)/ctrl/test-f/%.o,$(CTRL_SRC))
CTRL_TEST_LINK   := $(CTRL_OBJ_test) $(CTRL_PROTO_TEST) $(CTRL_PORT_TEST) $(CTRL_UTIL_TEST) $(CTRL_CORE_TEST)
CTRL_TEST_LINK_F := $(CTRL_OBJ_testf) $(subst /test-d/,/test-f/,$(CTRL_PROTO_TEST)) $(CTRL_PORT_TEST) \
                    $(CTRL_UTIL_TEST) $(patsubst src/core/%.c,$(BUILD)/test-f/core/%.o,$(CORE_SRC))
CTRL_TESTS := $(addprefix $(BUILD)/tests/ctrl/,$(CTRL_TEST_NAMES)) \
              $(addprefix $(BUILD)/tests/ctrl/f/,$(CTRL_TEST_NAMES_F))

$(BUILD)/ctrl/test-f/%.o: src/ctrl/%.c $(CTRL_HDR)
	@mkdir -p $(@D)
	$(CC) $(CSTD) $(WARN) -O1 -g $(SAN) $(INC) -DSC_REAL_FLOAT -c $< -o $@

$(BUILD)/tests/ctrl/test_app: tests/ctrl/test_app.c $(BUILD)/app/test/app.o
$(BUILD)/tests/ctrl/test_app: CTRL_EXTRA := $(BUILD)/app/test/app.o
$(BUILD)/tests/ctrl/f/%: tests/ctrl/%.c $(CTRL_TEST_COMMON) $(CTRL_TEST_HDR) $(CTRL_TEST_LINK_F) $(CTRL_HDR)
	@mkdir -p $(@D)
	$(CC) $(CTRL_TEST_CFLAGS) -DSC_REAL_FLOAT $< $(CTRL_TEST_COMMON) $(CTRL_TEST_LINK_F) -lcmocka -lm -o $@
$(BUILD)/tests/ctrl/%: tests/ctrl/%.c $(CTRL_TEST_COMMON) $(CTRL_TEST_HDR) $(CTRL_TEST_LINK) $(CTRL_HDR)
	@mkdir -p $(@D)
	$(CC) $(CTRL_TEST_CFLAGS) $< $(CTRL_TEST_COMMON) $(CTRL_EXTRA) $(CTRL_TEST_LINK) -lcmocka -lm -o $@

# closed loop with the simulator (ODE) in one process over the loopback port.
# sim/module.mk is included after this fragment: its sanitized objects
# (build/sim/test/NAME.o, built by its pattern rule) are named by path.
ifneq ($(wildcard sim/module.mk),)
CTRL_SIM_OBJ := $(patsubst sim/%.c,$(BUILD)/sim/test/%.o,$(filter-out sim/main.c sim/bench.c,$(wildcard sim/*.c)))
CTRL_ODE_CFLAGS := $(patsubst -I%,-isystem %,$(shell pkg-config --cflags ode 2>/dev/null))
CTRL_ODE_LIBS   := $(or $(shell pkg-config --libs ode 2>/dev/null),-lode)
CTRL_CLOSED_LOOP := $(BUILD)/tests/ctrl/test_closed_loop
$(CTRL_CLOSED_LOOP): tests/ctrl/test_closed_loop.c $(CTRL_SIM_OBJ) $(CTRL_TEST_LINK) $(CTRL_HDR) $(wildcard sim/*.h) \
                     $(wildcard config/*.conf)
	@mkdir -p $(@D)
	$(CC) $(CTRL_TEST_CFLAGS) $(CTRL_ODE_CFLAGS) -Isim $< $(CTRL_SIM_OBJ) $(CTRL_TEST_LINK) \
	  -lcmocka $(CTRL_ODE_LIBS) -lm -o $@
CTRL_TESTS += $(CTRL_CLOSED_LOOP)
endif

# controller.o and params.o may use the core, the protocol, math.h, memset/memcpy
# and (controller.o) params.o's sc_ctrl_params_* only
CTRL_ALLOWED := memset memcpy sqrt sqrtf cos cosf fabs fabsf round roundf floor floorf
.PHONY: test-ctrl check-ctrl-symbols check-ctrl-configs check-ctrl-params fuzz fuzz-ctrl-smoke bench-ctrl
check-ctrl-symbols: $(BUILD)/ctrl/d/controller.o $(BUILD)/ctrl/f/controller.o $(BUILD)/ctrl/d/params.o \
                    $(BUILD)/ctrl/f/params.o
	@set -e; bad=0; for o in $^; do \
	  syms=$$(nm -u --format=just-symbols $$o | sort -u); \
	  for s in $$syms; do case " $(CTRL_ALLOWED) " in *" $$s "*) continue;; esac; \
	    case $$s in sc_proto_*|sc_e2e_*|sc_kin_*|sc_arm_*|sc_force_*|sc_general_*|sc_motion_*|sc_two_point_*|\
	      sc_three_point_*|sc_contact_*|sc_twist_*|sc_wrench_*|sc_qr_*|sc_ctrl_params_*) ;; \
	      *) echo "check-ctrl-symbols: $$o uses '$$s'" >&2; bad=1;; esac; done; \
	  echo "check-ctrl-symbols: $$o: $$(echo $$syms)"; done; exit $$bad

# every shipped configuration loads (with its tool file) and initialises a controller
check-ctrl-configs: $(BUILD)/tests/ctrl/test_config
	@set -e; for c in config/*.conf; do $(BUILD)/tests/ctrl/test_config --check $$c; done

# the parameter table (include/seamctl/ctrl_params.def) and what follows from
# it: the fields in controller.h, the key table of docs/controller.md and
# config/vgroove.conf (python3 scripts/gen_params.py rewrites them)
check-ctrl-params:
	$(PYTHON) scripts/gen_params.py --check

# ---- fuzzing (clang + libFuzzer) --------------------------------------------
# Everything the target needs is compiled from source with clang, so the
# gcc-built objects stay untouched.
FUZZ_CC   ?= clang
FUZZ_TIME ?= 600
FUZZ_SMOKE_TIME ?= 30
FUZZ_DIR  := $(BUILD)/fuzz
FUZZ_BIN  := $(FUZZ_DIR)/fuzz_ctrl
FUZZ_SEED := $(FUZZ_DIR)/seed
FUZZ_SRC  := tests/ctrl/fuzz_ctrl.c src/ctrl/controller.c src/ctrl/params.c $(CORE_SRC) src/protocol/e2e.c src/protocol/frames.c \
             $(BUILD)/gen/seamctl_dbc.c
$(FUZZ_BIN): $(FUZZ_SRC) tests/ctrl/fuzz_ctrl.h $(CTRL_HDR) include/seamctl/protocol.h
	@command -v $(FUZZ_CC) >/dev/null || { echo "fuzz: $(FUZZ_CC) not found (apt-get install clang)" >&2; exit 1; }
	@mkdir -p $(@D)
	$(FUZZ_CC) -std=c99 -g -O1 -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=all \
	  $(INC) -Isrc/core -I$(BUILD)/gen $(FUZZ_SRC) -lm -o $@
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

# ---- benchmark ---------------------------------------------------------------
CTRL_BENCH := $(BUILD)/bench/bench_ctrl
$(CTRL_BENCH): tests/ctrl/bench_ctrl.c $(CTRL_TEST_COMMON) $(CTRL_TEST_HDR) $(CTRL_LIB) $(CTRL_PROTO_LIB) \
              $(CTRL_PORT_LIB) $(CTRL_UTIL_LIB) $(BUILD)/lib/libseamctl.a $(CTRL_HDR)
	@mkdir -p $(@D)
	$(CC) $(CSTD) $(WARN) -Wno-missing-prototypes $(OPT) $(INC) -Itests/ctrl -D_POSIX_C_SOURCE=200809L $< \
	  $(CTRL_TEST_COMMON) $(CTRL_LIB) $(CTRL_PROTO_LIB) $(CTRL_PORT_LIB) $(CTRL_UTIL_LIB) $(BUILD)/lib/libseamctl.a \
	  -lcmocka -lm -o $@
bench-ctrl: $(CTRL_BENCH)
	$(CTRL_BENCH) $(BUILD)/bench/ctrl.json

test-ctrl: $(BUILD)/.setup-system $(CTRL_TESTS) check-ctrl-symbols check-ctrl-configs check-ctrl-params $(CTRL_LIB_F)
	@set -e; for t in $(CTRL_TESTS); do echo "== $$t"; $$t; done
	$(MAKE) fuzz-ctrl-smoke

ALL_TARGETS += $(CTRL_LIB) $(CTRL_LIB_F)
TEST_TARGETS += test-ctrl
BENCH_TARGETS += bench-ctrl

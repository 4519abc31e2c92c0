# ---- fuzzing (clang + libFuzzer; docs/fuzzing.md) ---------------------------
# Every target is compiled from source with clang (libFuzzer's coverage
# instrumentation), so the gcc-built objects stay untouched:
#   fuzz_ctrl, fuzz_ctrl_f  the controller (tests/ctrl/fuzz_ctrl.c), double and
#                           float (-DSC_REAL_FLOAT, what the firmware runs)
#   fuzz_kvconf             the key = value parser and the controller's
#                           configuration and tool readers (tests/fuzz/fuzz_kvconf.c)
#   fuzz_proto              every decoder on raw frames of any ID and length
#                           (tests/fuzz/fuzz_proto.c)
#   fuzz_cmac               AES-CMAC and its tag verification against RFC 4493's
#                           construction (tests/fuzz/fuzz_cmac.c)
# tests/fuzz/run.sh runs one and prints its executions, coverage and what it
# reached (states, latches, statuses, message kinds).
## fuzz                  every fuzz target for FUZZ_TIME seconds each (150)
## fuzz-ctrl-smoke       the controller targets, FUZZ_SMOKE_TIME s each (10; part of test-ctrl)
## test-fuzz             the parser, decoder and MAC targets, FUZZ_SMOKE_TIME_SMALL s each (5; part of make test)
FUZZ_CC   ?= clang
FUZZ_TIME ?= 150
FUZZ_SMOKE_TIME ?= 10
FUZZ_SMOKE_TIME_SMALL ?= 5
FUZZ_DIR  := $(BUILD)/fuzz
FUZZ_SEED := $(FUZZ_DIR)/seed
# -O2, ASan and UBSan without its alignment, null and pointer-overflow
# checks: those three cost 4x the time of everything else on the step's
# fixed-size linear algebra (docs/fuzzing.md has the timing); ASan still
# catches a null or out-of-bounds access.
FUZZ_CFLAGS := -std=c99 -g -O2 -fsanitize=fuzzer,address,undefined \
               -fno-sanitize=alignment,null,pointer-overflow -fno-sanitize-recover=all
FUZZ_INC := $(INC) -Isrc/core -Isrc/ctrl -Itests/fuzz -I$(PROTO_GEN)
# The core's and the step's integer compares are mostly loop bounds: their
# trace-cmp hooks cost 20% and guide nothing (the inputs reach them through
# the harness and the decoders, which keep theirs).
FUZZ_NOCMP := -fno-sanitize-coverage=trace-cmp
$(FUZZ_DIR)/obj-d/src/core/%.o $(FUZZ_DIR)/obj-f/src/core/%.o: FUZZ_COV := $(FUZZ_NOCMP)
$(FUZZ_DIR)/obj-d/src/ctrl/%.o $(FUZZ_DIR)/obj-f/src/ctrl/%.o: FUZZ_COV := $(FUZZ_NOCMP)
# The float build's protocol objects serve fuzz_ctrl_f alone: their compares
# (scaling, CRC, AES) cost it 15% and are fuzzed with their hooks by
# fuzz_proto and fuzz_cmac, whose objects (obj-d) keep them.
$(FUZZ_DIR)/obj-f/src/protocol/%.o $(FUZZ_DIR)/obj-f/$(PROTO_GEN)/%.o: FUZZ_COV := $(FUZZ_NOCMP)
$(FUZZ_DIR)/obj-d/%.o: %.c | $(PROTO_GEN_HDR)
	@command -v $(FUZZ_CC) >/dev/null || { echo "fuzz: $(FUZZ_CC) not found (scripts/setup-system.sh)" >&2; exit 1; }
	@mkdir -p $(@D)
	$(FUZZ_CC) $(FUZZ_CFLAGS) $(FUZZ_COV) $(FUZZ_INC) $(DEPFLAGS) -c $< -o $@
$(FUZZ_DIR)/obj-f/%.o: %.c | $(PROTO_GEN_HDR)
	@command -v $(FUZZ_CC) >/dev/null || { echo "fuzz: $(FUZZ_CC) not found (scripts/setup-system.sh)" >&2; exit 1; }
	@mkdir -p $(@D)
	$(FUZZ_CC) $(FUZZ_CFLAGS) $(FUZZ_COV) -DSC_REAL_FLOAT $(FUZZ_INC) $(DEPFLAGS) -c $< -o $@

FUZZ_LIB_SRC := tests/fuzz/fuzz_stats.c $(CORE_SRC) $(PROTO_SRC) $(PROTO_GEN_SRC)
FUZZ_SRC_ctrl   := tests/ctrl/fuzz_ctrl.c $(CTRL_STEP_SRC) $(FUZZ_LIB_SRC)
FUZZ_SRC_kvconf := tests/fuzz/fuzz_kvconf.c src/util/kvconf.c src/util/number.c src/util/tool.c src/ctrl/config.c $(CTRL_STEP_SRC) $(FUZZ_LIB_SRC)
FUZZ_SRC_proto  := tests/fuzz/fuzz_proto.c $(FUZZ_LIB_SRC)
FUZZ_SRC_cmac   := tests/fuzz/fuzz_cmac.c $(FUZZ_LIB_SRC)
FUZZ_TARGETS := ctrl ctrl_f kvconf proto cmac
# $(call fuzz_link,BINARY,OBJ_DIR,SOURCES)
define fuzz_link
$(1): $(patsubst %.c,$(2)/%.o,$(3))
	$$(FUZZ_CC) $$(FUZZ_CFLAGS) $$^ -lm -o $$@
endef
$(eval $(call fuzz_link,$(FUZZ_DIR)/fuzz_ctrl,$(FUZZ_DIR)/obj-d,$(FUZZ_SRC_ctrl)))
$(eval $(call fuzz_link,$(FUZZ_DIR)/fuzz_ctrl_f,$(FUZZ_DIR)/obj-f,$(FUZZ_SRC_ctrl)))
$(eval $(call fuzz_link,$(FUZZ_DIR)/fuzz_kvconf,$(FUZZ_DIR)/obj-d,$(FUZZ_SRC_kvconf)))
$(eval $(call fuzz_link,$(FUZZ_DIR)/fuzz_proto,$(FUZZ_DIR)/obj-d,$(FUZZ_SRC_proto)))
$(eval $(call fuzz_link,$(FUZZ_DIR)/fuzz_cmac,$(FUZZ_DIR)/obj-d,$(FUZZ_SRC_cmac)))

# seeds: the controller's from fuzz_seed_gen; the parser's from the shipped
# configurations, tools and scenes; the decoders' from fuzz_proto_seed
$(FUZZ_DIR)/fuzz_seed_gen: tests/ctrl/fuzz_seed_gen.c tests/ctrl/fuzz_ctrl.h
	@mkdir -p $(@D)
	$(CC) $(CSTD) $(WARN) -Wno-missing-prototypes -O1 $(INC) -D_POSIX_C_SOURCE=200809L $< -o $@
$(FUZZ_SEED)/ctrl/.done: $(FUZZ_DIR)/fuzz_seed_gen
	@rm -rf $(@D) && mkdir -p $(@D)
	$(FUZZ_DIR)/fuzz_seed_gen $(@D)
	@touch $@
$(FUZZ_SEED)/kvconf/.done: $(wildcard config/*.conf sim/tools/*.tool sim/scenes/*.scene)
	@rm -rf $(@D) && mkdir -p $(@D)
	cp $^ $(@D)/
	@touch $@
# messages of 0, 16, 17 and 48 bytes of 0x08, key bytes 0x08, tag length 8
$(FUZZ_SEED)/cmac/.done:
	@rm -rf $(@D) && mkdir -p $(@D)
	@set -e; for n in 0 16 17 48; do head -c $$((18 + n)) /dev/zero | tr '\000' '\010' > $(@D)/len$$n; done
	@touch $@
$(FUZZ_SEED)/proto/.done: $(FUZZ_DIR)/fuzz_proto
	@rm -rf $(@D) && mkdir -p $(@D)
	FUZZ_PROTO_SEED=$(@D) $(FUZZ_DIR)/fuzz_proto -runs=0 -artifact_prefix=$(FUZZ_DIR)/ >/dev/null 2>&1 || { echo "fuzz: fuzz_proto could not write its seeds" >&2; exit 1; }
	@touch $@
FUZZ_SEED_ctrl := $(FUZZ_SEED)/ctrl
FUZZ_SEED_ctrl_f := $(FUZZ_SEED)/ctrl
FUZZ_SEED_kvconf := $(FUZZ_SEED)/kvconf
FUZZ_SEED_proto := $(FUZZ_SEED)/proto
FUZZ_SEED_cmac := $(FUZZ_SEED)/cmac
FUZZ_MAXLEN_ctrl := 1024
FUZZ_MAXLEN_ctrl_f := 1024
FUZZ_MAXLEN_kvconf := 4096
FUZZ_MAXLEN_proto := 80
FUZZ_MAXLEN_cmac := 82

# inputs kept from earlier runs, run as seeds too (tests/ctrl/fuzz_corpus/:
# what once aborted a check that was wrong, docs/fuzzing.md)
FUZZ_KEPT_ctrl := tests/ctrl/fuzz_corpus
FUZZ_KEPT_ctrl_f := tests/ctrl/fuzz_corpus

# $(call fuzz_run,TARGET,SECONDS)
fuzz_run = tests/fuzz/run.sh fuzz_$(1) $(FUZZ_DIR)/fuzz_$(1) $(2) $(FUZZ_MAXLEN_$(1)) $(FUZZ_DIR)/corpus-$(1) \
           $(FUZZ_SEED_$(1)) $(FUZZ_KEPT_$(1))
FUZZ_DEPS = $(addprefix $(FUZZ_DIR)/fuzz_,$(1)) $(foreach t,$(1),$(FUZZ_SEED_$(t))/.done)

# $(call fuzz_all,NAME,TARGETS,SECONDS): every target, even after a failure
fuzz_all = fail=; $(foreach t,$(2),$(call fuzz_run,$(t),$(3)) || fail="$$fail $(t)";) \
  [ -z "$$fail" ] || { echo "$(1): FAILED:$$fail" >&2; exit 1; }

.PHONY: fuzz fuzz-ctrl-smoke test-fuzz
fuzz: $(call FUZZ_DEPS,$(FUZZ_TARGETS))
	@$(call fuzz_all,fuzz,$(FUZZ_TARGETS),$(FUZZ_TIME))
fuzz-ctrl-smoke: $(call FUZZ_DEPS,ctrl ctrl_f)
	@$(call fuzz_all,fuzz-ctrl-smoke,ctrl ctrl_f,$(FUZZ_SMOKE_TIME))
test-fuzz: $(call FUZZ_DEPS,kvconf proto cmac)
	@$(call fuzz_all,test-fuzz,kvconf proto cmac,$(FUZZ_SMOKE_TIME_SMALL))

TEST_TARGETS += test-fuzz

# ---- extended benchmarks (bench/: controller step, peers, limits) ------------
# `make bench` runs bench/run.sh (the core's routines -> results.json), then
# every BENCH_TARGETS entry; the four below come last and extend
# build/bench/results.json (bench/merge.py keeps every key summarize.py wrote):
#   make bench-controller-step  sc_ctrl_step fed with recorded closed-loop inputs
#                               (one-, two-, three-point tasks against the
#                               simulator), timed per step (>= 100k steps per
#                               task, code layout and round) and counted per
#                               step under callgrind
#   make bench-peers            the two-point pipeline in Eigen (fixed-size), the
#                               arm kinematics in Orocos KDL and in Pinocchio:
#                               agreement with ours (check mode), time,
#                               instructions
#   make bench-limits           the scalar floating-point peak of this CPU and the
#                               bus load from the DBC
#   make bench-merge            everything -> build/bench/results.json, and a table
#   make test-bench             pytest tests/bench: the peers agree with ours
# The peers need g++, libeigen3-dev and liborocos-kdl-dev: `scripts/setup-system.sh
# peers` installs whichever is missing (root or sudo). Pinocchio is PyPI's C++
# build (libpinocchio and the Boost it links, pinned below), installed with
# the venv's pip into build/bench/pinocchio. Where that is impossible,
# bench-peers records why instead of failing `make bench`.
# Knobs: BX_LAYOUTS (code layouts of the step benchmark), BX_ROUNDS (rounds
# over them), BX_STEPS (timed steps per task and process), BX_COUNT_STEPS
# (steps per task counted under callgrind).
#
# Included last: uses CORE_LIB, PROTO_LIB, UTIL_LIB, CTRL_LIB, SIM_REL_OBJ, ...
## bench-controller-step sc_ctrl_step fed with recorded closed-loop inputs, timed and counted
## bench-peers           the two-point pipeline in Eigen, the kinematics in KDL and Pinocchio, against ours
## bench-peers-run       bench-peers once the packages are there (bench-peers calls it)
## bench-limits          the CPU's scalar floating-point peak and the bus load
## bench-merge           everything -> build/bench/results.json, and a table
## test-bench            pytest tests/bench: the peers agree with ours

BX_OUT   := $(BUILD)/bench
BX_BIN   := $(BX_OUT)/bin
BX_REC   := $(BX_OUT)/recordings
BX_STEP_DIR := $(BX_OUT)/controller_step
BX_PEER_DIR := $(BX_OUT)/peers
BX_TASKS := one_point two_point three_point
BX_CFLAGS := $(CSTD) $(WARN) $(OPT) $(INC)
BX_CTRL_LIBS := $(CTRL_LIB) $(PROTO_LIB) $(UTIL_LIB) $(CORE_LIB)
BX_OBJ := $(BX_OUT)/obj
BX_LAYOUTS ?= 0 32 64 96
BX_ROUNDS ?= 2
BX_STEPS ?= 100000
BX_COUNT_STEPS ?= 300
# valgrind's client-request header, if installed (make setup installs valgrind)
BX_NO_CG := $(shell printf '\043include <valgrind/callgrind.h>\n' | $(CC) -E -x c - >/dev/null 2>&1 || echo -DBENCH_NO_CALLGRIND)
BX_CALLGRIND := LD_BIND_NOW=1 valgrind --tool=callgrind --dump-instr=yes --dump-line=no --compress-strings=no \
                --compress-pos=no
# the Python of bench/run.sh: the venv's when it is >= 3.11
BX_PY = $(shell if [ -x $(VENV)/bin/python ] && $(VENV)/bin/python -c 'import sys; sys.exit(sys.version_info < (3, 11))' 2>/dev/null; \
          then echo $(VENV)/bin/python; else echo python3; fi)

.PHONY: bench-controller-step bench-peers bench-peers-run bench-limits bench-merge test-bench

# ---- recordings: the controller against the simulator, in one process ------
# the closed loop of tests/support/ (the one tests/ctrl/test_closed_loop runs), -O2
BX_RECORDER := $(BX_BIN)/record_loop
BX_CL_CFLAGS := $(BX_CFLAGS) $(ODE_CFLAGS) $(SIM_POSIX) -Isim -Itests/support
$(eval $(call compile_rule,$(BX_OBJ)/rec,bench,$(BX_CL_CFLAGS)))
$(eval $(call compile_rule,$(BX_OBJ)/rec,tests/support,$(BX_CL_CFLAGS)))
BX_CL_OBJ := $(patsubst tests/support/%.c,$(BX_OBJ)/rec/%.o,$(wildcard tests/support/*.c))
$(BX_RECORDER): $(BX_OBJ)/rec/record_loop.o $(BX_CL_OBJ) $(SIM_REL_OBJ) $(CTRL_LIB) $(SIM_DEP_LIBS)
	@mkdir -p $(@D)
	$(CC) $^ $(ODE_LIBS) -lm -o $@

$(BX_REC)/%.rec: $(BX_RECORDER) $(wildcard config/*.conf) $(wildcard sim/scenes/*.scene) $(wildcard sim/tools/*.tool)
	@mkdir -p $(@D)
	$(BX_RECORDER) $* $@
BX_RECORDINGS := $(patsubst %,$(BX_REC)/%.rec,$(BX_TASKS))

# ---- the controller step, replayed ------------------------------------------
# One build per code layout (BENCH_PAD bytes of padding before the libraries,
# as bench/run.sh does for the core); every layout is timed.
BX_STEP_BINS := $(patsubst %,$(BX_BIN)/controller_step-pad%,$(BX_LAYOUTS))
BX_STEP := $(BX_BIN)/controller_step
$(BX_OBJ)/step-pad%/controller_step.o: bench/controller_step.c
	@mkdir -p $(@D)
	$(CC) $(BX_CFLAGS) $(BX_NO_CG) -DBENCH_PAD=$* $(DEPFLAGS) -c $< -o $@
$(eval $(call compile_rule,$(BX_OBJ)/step,bench,$(BX_CFLAGS) $(BX_NO_CG)))
$(BX_BIN)/controller_step-pad%: $(BX_OBJ)/step-pad%/controller_step.o $(BX_CTRL_LIBS)
	@mkdir -p $(@D)
	$(CC) $^ -lm -o $@
$(BX_STEP): $(BX_OBJ)/step/controller_step.o $(BX_CTRL_LIBS)
	@mkdir -p $(@D)
	$(CC) $^ -lm -o $@

# the inputs of the peers: the two-point window, as the controller saw it
BX_INPUTS := $(BX_REC)/two_point.inputs
$(BX_INPUTS): $(BX_REC)/two_point.rec $(BX_STEP)
	$(BX_STEP) export --out $@ $<

bench-controller-step: $(BX_STEP_BINS) $(BX_STEP) $(BX_RECORDINGS) $(BX_INPUTS)
	@rm -rf $(BX_STEP_DIR) && mkdir -p $(BX_STEP_DIR)
	@echo "bench-controller-step: $(BX_ROUNDS) round(s) x layouts (+bytes) $(BX_LAYOUTS), $(BX_STEPS) steps per task each"
	@set -e; for r in $$(seq 1 $(BX_ROUNDS)); do for p in $(BX_LAYOUTS); do \
	  $(BX_BIN)/controller_step-pad$$p time --steps $(BX_STEPS) --out $(BX_STEP_DIR)/time_r$${r}_pad$$p $(BX_RECORDINGS); \
	done; done
	@if [ -z "$(BX_NO_CG)" ] && command -v valgrind >/dev/null && command -v objdump >/dev/null; then \
	  mkdir -p $(BX_STEP_DIR)/callgrind; \
	  echo "bench-controller-step: counting $(BX_COUNT_STEPS) steps per task under callgrind"; \
	  $(BX_CALLGRIND) --callgrind-out-file=$(BX_STEP_DIR)/callgrind/cg.out $(BX_STEP) count --steps $(BX_COUNT_STEPS) \
	    $(BX_RECORDINGS) > $(BX_STEP_DIR)/callgrind/count_stdout.txt 2> $(BX_STEP_DIR)/callgrind/valgrind.log \
	    || { echo "bench-controller-step: the callgrind run failed (see $(BX_STEP_DIR)/callgrind/valgrind.log)" >&2; exit 1; }; \
	  rm -f $(BX_STEP_DIR)/callgrind/cg.out; \
	  objdump -d --no-show-raw-insn $(BX_STEP) > $(BX_STEP_DIR)/controller_step.dis; \
	else echo "bench-controller-step: no valgrind: instruction counts are left out" >&2; fi

# ---- peers: Eigen and KDL ----------------------------------------------------
# C++ at the core's optimisation level ($(OPT) = -O2), no -march (baseline
# x86-64, like the core), -DNDEBUG as the peers' users build a release (Eigen's
# and Pinocchio's assertions off; the core has none); KDL itself is Debian's
# shared library.
BX_CXX      ?= g++
BX_CXXFLAGS := -std=c++17 $(OPT) -DNDEBUG -Wall -Wextra -Werror -isystem /usr/include/eigen3 -Ibench/peers
# BX_PIN_INST=1 (default): Pinocchio's algorithms from its shared library's
# explicit instantiations, as its CMake target links them; 0: compiled here
# from its headers (the same speed, docs/performance.md)
BX_PIN_INST ?= 1
BX_PIN_OBJ  := $(BX_OUT)/peers-obj/pinocchio-inst$(BX_PIN_INST).o
# the knob's last value, rewritten only when it changes: bench_peers relinks then
BX_PIN_KNOB := $(BX_OUT)/peers-obj/pinocchio-inst.knob
# (bx-pin-knob-force: no recipe, no file, so always out of date: the classic
# FORCE idiom; the knob file itself changes only with the value)
bx-pin-knob-force:
$(BX_PIN_KNOB): bx-pin-knob-force
	@mkdir -p $(@D); [ "$$(cat $@ 2>/dev/null)" = "$(BX_PIN_INST)" ] || echo "$(BX_PIN_INST)" > $@
BX_PEERS_OBJ := $(BX_OUT)/peers-obj/ours.o $(BX_OUT)/peers-obj/inputs.o $(BX_OUT)/peers-obj/eigen.o \
                $(BX_OUT)/peers-obj/kdl.o $(BX_PIN_OBJ) $(BX_OUT)/peers-obj/bench_peers.o
$(eval $(call compile_rule,$(BX_OUT)/peers-obj,bench/peers,$(BX_CFLAGS) -Ibench/peers))
$(BX_OUT)/peers-obj/%.o: bench/peers/%.cpp
	@mkdir -p $(@D)
	@bash scripts/setup-system.sh peers
	$(BX_CXX) $(BX_CXXFLAGS) $(BX_NO_CG) $(DEPFLAGS) -c $< -o $@
# Pinocchio from PyPI (C++ headers and libraries), with the definitions its
# CMake targets carry (lib/cmake/pinocchio/pinocchioTargets.cmake), and
# libpinocchio_default linked (BX_PIN_INST=1) or not (0).
BX_COMMA      := ,
BX_PIN_PKGS   := libpinocchio==4.1.0 cmeel-boost==1.90.0
BX_PIN_DIR    := $(BX_OUT)/pinocchio
BX_PIN_PREFIX := $(abspath $(BX_PIN_DIR))/cmeel.prefix
BX_PIN_STAMP  := $(BX_PIN_DIR)/.installed
BX_PIN_DEFS   := -DBOOST_MPL_LIMIT_LIST_SIZE=30 -DBOOST_MPL_LIMIT_VECTOR_SIZE=30 -DBOOST_MPL_CFG_NO_PREPROCESSED_HEADERS \
                 -DBOOST_FUSION_INVOKE_MAX_ARITY=12 $(if $(filter 1,$(BX_PIN_INST)),-DPINOCCHIO_ENABLE_TEMPLATE_INSTANTIATION)
BX_PIN_LIBS   := $(if $(filter 1,$(BX_PIN_INST)),-L$(BX_PIN_PREFIX)/lib -lpinocchio_default -Wl$(BX_COMMA)-rpath$(BX_COMMA)$(BX_PIN_PREFIX)/lib)
# installed whole or not at all (a failed pip leaves no half tree behind)
$(BX_PIN_STAMP): | $(VENV)/.installed
	@rm -rf $(BX_PIN_DIR) $(BX_PIN_DIR).tmp
	$(VENV)/bin/python -m pip install --quiet --disable-pip-version-check --no-deps --target $(BX_PIN_DIR).tmp $(BX_PIN_PKGS)
	@mv $(BX_PIN_DIR).tmp $(BX_PIN_DIR) && touch $@
$(BX_PIN_OBJ): bench/peers/pinocchio.cpp $(BX_PIN_STAMP)
	@mkdir -p $(@D)
	$(BX_CXX) $(BX_CXXFLAGS) -isystem $(BX_PIN_PREFIX)/include $(BX_PIN_DEFS) $(DEPFLAGS) -c $< -o $@
BX_PEERS := $(BX_BIN)/bench_peers
$(BX_PEERS): $(BX_PEERS_OBJ) $(CORE_LIB) $(BX_PIN_KNOB)
	@mkdir -p $(@D)
	$(BX_CXX) $(OPT) $(BX_PEERS_OBJ) $(CORE_LIB) -lorocos-kdl $(BX_PIN_LIBS) -lm -o $@

# Without the packages (and no way to install them) the peers are skipped
# and the reason recorded; a disagreement is recorded too (check.json,
# "pass": false) and fails `make test-bench`, not `make bench`.
bench-peers: $(BX_INPUTS)
	@rm -rf $(BX_PEER_DIR) && mkdir -p $(BX_PEER_DIR)
	@if bash scripts/setup-system.sh peers && $(MAKE) --no-print-directory $(BX_PIN_STAMP); then \
	  $(MAKE) --no-print-directory bench-peers-run; else \
	  echo '{"error": "g++, libeigen3-dev, liborocos-kdl-dev or PyPI'"'"'s $(BX_PIN_PKGS) missing and not installable (scripts/setup-system.sh peers, pip)"}' \
	    > $(BX_PEER_DIR)/error.json; echo "bench-peers: skipped, see $(BX_PEER_DIR)/error.json" >&2; fi
bench-peers-run: $(BX_PEERS) $(BX_INPUTS)
	@mkdir -p $(BX_PEER_DIR)
	@{ echo "cxx=$$($(BX_CXX) --version | head -n 1)"; echo "cxxflags=$(BX_CXXFLAGS)"; \
	   echo "eigen=$$(dpkg-query -W -f='$${Version}' libeigen3-dev 2>/dev/null)"; \
	   echo "kdl=$$(dpkg-query -W -f='$${Version}' liborocos-kdl-dev 2>/dev/null)"; \
	   echo "pinocchio=$$(sed -n 's/^Version: //p' $(BX_PIN_DIR)/libpinocchio-*.dist-info/METADATA) (PyPI libpinocchio)"; \
	   echo "pinocchio_defs=$(BX_PIN_DEFS)"; echo "pinocchio_libs=$(BX_PIN_LIBS)"; } > $(BX_PEER_DIR)/meta.txt
	$(BX_PEERS) check $(BX_INPUTS) $(BX_PEER_DIR)/check.json || echo "bench-peers: the peers DISAGREE with ours: $(BX_PEER_DIR)/check.json" >&2
	$(BX_PEERS) time $(BX_INPUTS) $(BX_PEER_DIR)/time.json
	@if [ -z "$(BX_NO_CG)" ] && command -v valgrind >/dev/null && command -v objdump >/dev/null; then \
	  mkdir -p $(BX_PEER_DIR)/callgrind; \
	  echo "bench-peers: counting instructions under callgrind"; \
	  $(BX_CALLGRIND) --callgrind-out-file=$(BX_PEER_DIR)/callgrind/cg.out $(BX_PEERS) count $(BX_INPUTS) \
	    > $(BX_PEER_DIR)/callgrind/count_stdout.txt 2> $(BX_PEER_DIR)/callgrind/valgrind.log \
	    || { echo "bench-peers: the callgrind run failed (see $(BX_PEER_DIR)/callgrind/valgrind.log)" >&2; exit 1; }; \
	  rm -f $(BX_PEER_DIR)/callgrind/cg.out; \
	  objdump -d --no-show-raw-insn $(BX_PEERS) > $(BX_PEER_DIR)/bench_peers.dis; fi

# ---- limits: the CPU's scalar peak, the bus ------------------------------------
BX_FP_PEAK := $(BX_BIN)/fp_peak
$(BX_FP_PEAK): bench/fp_peak.c
	@mkdir -p $(@D)
	$(CC) $(BX_CFLAGS) $< -o $@
bench-limits: $(BX_FP_PEAK)
	$(BX_FP_PEAK) --out $(BX_OUT)/fp_peak.json
	@# busload.py exits 1 above its --limit: the JSON is written all the same
	$(VENV)/bin/python scripts/busload.py src/protocol/seamctl.dbc --json $(BX_OUT)/busload.json > $(BX_OUT)/busload.txt || true
	@test -s $(BX_OUT)/busload.json
	@tail -n 3 $(BX_OUT)/busload.txt

# ---- merge ---------------------------------------------------------------------
bench-merge:
	@test -f $(BX_OUT)/sim.json || $(MAKE) --no-print-directory bench-sim
	$(BX_PY) bench/merge.py --build $(BX_OUT) --out $(BX_OUT)/results.json

BENCH_TARGETS += bench-controller-step bench-peers bench-limits bench-merge

# ---- tests of the peers' agreement ------------------------------------------------
test-bench: $(VENV)/.installed $(BX_INPUTS) $(BX_RECORDINGS) $(BX_STEP)
	@bash scripts/setup-system.sh peers
	$(MAKE) --no-print-directory $(BX_PEERS)
	BENCH_PEERS=$(BX_PEERS) BENCH_INPUTS=$(BX_INPUTS) BENCH_STEP=$(BX_STEP) BENCH_RECORDINGS=$(BX_REC) \
	  $(VENV)/bin/python -m pytest -q tests/bench
TEST_TARGETS += test-bench

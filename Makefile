# shearbench — build, install dependencies, test, run, benchmark.
#
#   make            build build/shearbench (only builds: says which packages
#                   are missing and the `make deps` to run)
#   make deps       install the missing Debian packages of harness/debian-packages.txt
#                   (as root; otherwise prints the one apt-get line and stops)
#   make run        make deps, build, run harness/matrices/quick.ini, print tables, write the report
#   make test       make deps, build, run the whole test suite ("tests: N passed, N failed, N skipped")
#   make paper      the paper's figures at its scale (harness/matrices/paper-*.ini, simulated),
#                   the findings table, the report published in reports/paper/
#   make check-deps build, then audit the package list against every header,
#                   library and program the suite uses (tests/check-deps.sh)
#   make SANITIZE=address,undefined | SANITIZE=thread   sanitizer builds (own build dir)
#   make BUILD=dir  build into another folder (parallel work trees, helpers)
#   make pgo        a profile-guided build, build-pgo/shearbench (trained on
#                   colin27 and the CT phantom, PGO_TRAIN below)

SHELL := /bin/bash
CC    ?= cc
CXX   ?= c++

# Debian packages: one a line in DEB_LIST, "PACKAGE NEED # why" (NEED: build,
# run or test). `make deps` installs them all; builds check the build ones.
DEB_LIST     := harness/debian-packages.txt
DEB_PACKAGES := $(shell sed -e 's/\#.*//' $(DEB_LIST) | awk 'NF { print $$1 }')
DEB_BUILD    := $(shell sed -e 's/\#.*//' $(DEB_LIST) | awk '$$2 == "build" { print $$1 }')
deb_missing   = $(shell for p in $(1); do dpkg-query -W -f='$${db:Status-Abbrev}' $$p 2>/dev/null | grep -q '^ii' || echo $$p; done)

SANITIZE ?=
ifeq ($(SANITIZE),)
  BUILD ?= build
  SANFLAGS :=
else ifeq ($(SANITIZE),address,undefined)
  BUILD ?= build-asan
  SANFLAGS := -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined
else ifeq ($(SANITIZE),address)
  BUILD ?= build-asan
  SANFLAGS := -fsanitize=address -fno-omit-frame-pointer
else ifeq ($(SANITIZE),undefined)
  BUILD ?= build-ubsan
  SANFLAGS := -fsanitize=undefined -fno-sanitize-recover=undefined
else ifeq ($(SANITIZE),thread)
  BUILD ?= build-tsan
  SANFLAGS := -fsanitize=thread
else ifeq ($(SANITIZE),fuzzer)
  # the library for libFuzzer targets (make fuzz-smoke): clang, coverage
  # instrumentation without libFuzzer's main, ASan and UBSan (UB aborts)
  BUILD ?= build-fuzz
  SANFLAGS := -fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer
else ifeq ($(SANITIZE),coverage)
  # clang's source-based coverage (make fuzz-coverage)
  BUILD ?= build-cov
  SANFLAGS := -fprofile-instr-generate -fcoverage-mapping
else
  $(error unknown SANITIZE='$(SANITIZE)': use address,undefined | address | undefined | thread | fuzzer | coverage)
endif

OPT      ?= -O2
# Profile-guided builds (`make pgo` runs both stages): PGO=gen instruments,
# PGO=use compiles with the profiles the instrumented binary wrote next to its
# objects. Neither changes an image: no flag here alters floating point.
PGO      ?=
ifeq ($(PGO),)
  PGOFLAGS :=
else ifeq ($(PGO),gen)
  PGOFLAGS := -fprofile-generate -fprofile-update=atomic
else ifeq ($(PGO),use)
  PGOFLAGS := -fprofile-use -fprofile-partial-training -Wno-missing-profile
else
  $(error unknown PGO='$(PGO)': use gen | use (or `make pgo`))
endif
# Code for the CPU it is built on (the suite measures this machine); images
# do not depend on it: no FMA contraction, so every build, vector width and
# optimization level computes the same IEEE operations (`make check-fp`).
# `make ARCH=` builds for the baseline of the architecture.
ARCH     ?= -march=native
WARN     := -Wall -Wextra -Wshadow -Wmissing-prototypes -Wstrict-prototypes \
            -Wvla -Wformat=2 -Wpointer-arith -Wcast-align -Wundef -Werror=implicit-function-declaration
CPPFLAGS += -D_GNU_SOURCE -I/usr/include/nifti
# Layers, lowest first. A folder includes headers of its own layer and of the
# layers before it, never of one after it: each compiles with the include
# paths of its layer and those below (LAYER_INC), and `make check-layers`
# (tests/check-layers.sh) checks every #include against this order.
#   kernels/base     errors, allocation, files, text, INI and JSON helpers, statistics
#   kernels          the renderer and its volume type
#   datasets         loaders, generators, catalog, scenes
#   machines         machine descriptions and the simulator
#   harness          runs, thread team, counters, matrix, records, tuner, probe
#   reports          tables and plots from records
#   harness/commands main.c and one file per subcommand
LAYERS   := kernels/base kernels datasets machines harness reports harness/commands
$(foreach l,$(LAYERS),$(eval LAYER_INC_$(l) := $(LAYER_INC_$(lastword $(layers_below))) -I$(l))$(eval layers_below += $(l)))
layer_inc = $(LAYER_INC_$(patsubst %/,%,$(dir $(1))))
ALL_INC  := $(addprefix -I,$(LAYERS))
GIT_COMMIT := $(shell git rev-parse --short HEAD 2>/dev/null || echo unknown)
CFLAGS   += -std=c11 $(OPT) $(ARCH) -ffp-contract=off -g $(WARN) $(SANFLAGS) $(PGOFLAGS) -pthread
CXXFLAGS += -std=c++17 $(OPT) -g -Wall -Wextra $(SANFLAGS) $(PGOFLAGS) -pthread \
            $(shell pkg-config --cflags OpenImageIO 2>/dev/null)
PKGS     := OpenEXR OpenImageIO hwloc jansson inih numa zlib
LDLIBS   += $(shell pkg-config --libs $(PKGS) 2>/dev/null) -lniftiio -lznz \
            -lpfm -lvolpack -lm -lstdc++
LDFLAGS  += $(SANFLAGS) $(PGOFLAGS) -pthread

MAIN_SRC := harness/commands/main.c
C_SRCS   := $(filter-out $(MAIN_SRC),$(wildcard $(addsuffix /*.c,$(LAYERS))))
CXX_SRCS := $(wildcard $(addsuffix /*.cc,$(LAYERS)))
OBJS     := $(C_SRCS:%.c=$(BUILD)/%.o) $(CXX_SRCS:%.cc=$(BUILD)/%.o)
TEST_SRCS:= $(wildcard tests/test_*.c)
TESTS    := $(TEST_SRCS:tests/%.c=$(BUILD)/tests/%)
# Fuzz targets (tests/fuzz/fuzz_NAME.c): with any compiler they link
# tests/fuzz/driver.c and run their corpus tests/fuzz/corpus/NAME in
# `make test`; with clang they are libFuzzer programs (fuzz-smoke, fuzz).
FUZZ_SRCS  := $(wildcard tests/fuzz/fuzz_*.c)
FUZZ_NAMES := $(FUZZ_SRCS:tests/fuzz/fuzz_%.c=%)
FUZZ_PLAIN := $(FUZZ_NAMES:%=$(BUILD)/tests/fuzz/fuzz_%)
BIN      := $(BUILD)/shearbench
STAMP    := $(BUILD)/.deps-ok

.PHONY: all deps run test test-only run-only check-deps check-layers print-layers check-tsan check-slurm bench-serial bench-parallel bench-sim check-sim-stable paper \
        bench-effects check-fp pgo clean fuzz-build fuzz-corpus fuzz-coverage fuzz-smoke fuzz print-fuzz-inc print-ldlibs
all: $(BIN)

# Dependencies. `make deps` installs what is missing (root), or says the one
# line to run and stops; `make run` and `make test` call it first. Builds
# only check the build packages (the stamp is remade when the list changes).
deps:
	@missing="$(call deb_missing,$(DEB_PACKAGES))"; \
	if [ -n "$$missing" ]; then \
	  if [ "$$(id -u)" = 0 ]; then \
	    echo "installing missing Debian packages:" $$missing; \
	    (apt-get update -qq && DEBIAN_FRONTEND=noninteractive apt-get install -y -qq $$missing) \
	      || { echo "apt-get install failed" >&2; exit 1; }; \
	  else \
	    echo "shearbench needs Debian packages that are not installed. Run, as root:" >&2; \
	    echo "  apt-get install -y" $$missing >&2; exit 1; \
	  fi; \
	fi
$(STAMP): $(DEB_LIST)
	@missing="$(call deb_missing,$(DEB_BUILD))"; \
	if [ -n "$$missing" ]; then \
	  echo "shearbench: the build needs Debian packages that are not installed:" $$missing >&2; \
	  echo "  run \`make deps\` as root (it installs them), or: apt-get install -y" $$missing >&2; exit 1; \
	fi
	@mkdir -p $(BUILD) && touch $@

# Provenance. The flags stamp holds the compilers' versions and every flag;
# it is rewritten only when that text changes, and every object depends on
# it (so `make OPT=-O0` into the same folder rebuilds). The build-info
# source (harness/build-info.sh: commit, dirty state, compiler, flags) is
# regenerated on every make and rewritten only when it changes.
FLAGS_TEXT := $(shell $(CC) --version 2>/dev/null | head -n1) | $(shell $(CXX) --version 2>/dev/null | head -n1) | \
  $(CPPFLAGS) | $(CFLAGS) | $(CXXFLAGS) | $(LDFLAGS) | $(LDLIBS)
BUILD_FLAGS := $(strip $(OPT) $(ARCH) $(SANFLAGS) $(PGOFLAGS))
$(BUILD)/.flags: FORCE | $(STAMP)
	@printf '%s\n' '$(subst ','\'',$(FLAGS_TEXT))' | cmp -s - $@ 2>/dev/null || \
	  printf '%s\n' '$(subst ','\'',$(FLAGS_TEXT))' > $@
$(BUILD)/build-info.c: FORCE | $(STAMP)
	@harness/build-info.sh '$(BUILD)' '$(BUILD_FLAGS)' '$(subst ','\'',$(FLAGS_TEXT))' > $@.tmp && \
	  { cmp -s $@.tmp $@ && rm -f $@.tmp || mv -f $@.tmp $@; }
$(BUILD)/build-info.o: $(BUILD)/build-info.c $(BUILD)/.flags harness/sw_build_info.h
	$(CC) $(CPPFLAGS) $(LAYER_INC_harness) $(CFLAGS) -c $< -o $@
FORCE:

$(BUILD)/%.o: %.c $(BUILD)/.flags | $(STAMP)
	@mkdir -p $(dir $@)
	$(CC) $(CPPFLAGS) $(call layer_inc,$<) $(CFLAGS) -MD -MP -c $< -o $@

$(BUILD)/%.o: %.cc $(BUILD)/.flags | $(STAMP)
	@mkdir -p $(dir $@)
	$(CXX) $(CPPFLAGS) $(call layer_inc,$<) $(CXXFLAGS) -MD -MP -c $< -o $@

$(BUILD)/libshearbench.a: $(OBJS)
	@rm -f $@
	ar rcs $@ $^

# The binary relinks whenever its build info changes (a commit, an edit, other
# flags). Test programs link the build info too but only order-only: a change
# of nothing but the build info (a commit, a README edit) does not relink
# every test; any code change relinks them through the library anyway.
$(BIN): $(BUILD)/harness/commands/main.o $(BUILD)/build-info.o $(BUILD)/libshearbench.a
	$(CC) $(LDFLAGS) $^ $(LDLIBS) -o $@

$(BUILD)/tests/%: tests/%.c $(BUILD)/libshearbench.a $(BUILD)/.flags | $(STAMP) $(BUILD)/build-info.o
	@mkdir -p $(dir $@)
	$(CC) $(CPPFLAGS) $(ALL_INC) -Itests $(CFLAGS) -MD -MP $< $(BUILD)/build-info.o $(BUILD)/libshearbench.a $(LDFLAGS) $(LDLIBS) -lcmocka -o $@

$(BUILD)/tests/fuzz/fuzz_%: tests/fuzz/fuzz_%.c tests/fuzz/driver.c $(wildcard tests/fuzz/*.h) $(BUILD)/libshearbench.a | $(STAMP) $(BUILD)/build-info.o
	@mkdir -p $(dir $@)
	$(CC) $(CPPFLAGS) $(ALL_INC) -Itests/fuzz $(CFLAGS) $< tests/fuzz/driver.c $(BUILD)/build-info.o $(BUILD)/libshearbench.a $(LDFLAGS) $(LDLIBS) -o $@

# `make test` = `make deps`, then the build and the suite (tests/run.sh: each
# program in its own HOME and XDG folders, a timeout each, skips with reasons).
test:
	@$(MAKE) --no-print-directory deps
	@$(MAKE) --no-print-directory test-only
test-only: $(BIN) $(TESTS) $(FUZZ_PLAIN)
	@BUILD=$(BUILD) tests/run.sh $(TESTS) $(FUZZ_PLAIN)

# The package list against what this build read, links and runs.
check-deps: $(BIN) $(TESTS)
	tests/check-deps.sh --list $(DEB_LIST) --build $(BUILD) --cc '$(CC)' --cxx '$(CXX)' --libs '$(LDLIBS) -lcmocka'

# Every #include against the layer order (LAYERS above): tests/check-layers.sh.
check-layers:
	@tests/check-layers.sh $(LAYERS)
print-layers:
	@echo $(LAYERS)

# The thread team under ThreadSanitizer: the determinism matrix of the
# variants (tests/test_variants.c) in a TSan build of its own (5-15 times
# slower: a longer timeout).
check-tsan:
	$(MAKE) SANITIZE=thread build-tsan/tests/test_variants
	TSAN_OPTIONS="halt_on_error=1 second_deadlock_stack=1" SW_TEST_TIMEOUT=$${SW_TEST_TIMEOUT:-1800} \
	  tests/run.sh build-tsan/tests/test_variants

# A real one-node Slurm cluster (munged, slurmctld, slurmd as root, state in
# a temporary folder): quick.ini as a job array, a task cancelled and
# resumed, the merge checked against the matrix's cells; every daemon it
# started is stopped (tests/slurm/check-slurm.sh).
check-slurm: $(BIN)
	tests/slurm/check-slurm.sh $(BIN) harness/matrices/quick.ini

run:
	@$(MAKE) --no-print-directory deps
	@$(MAKE) --no-print-directory run-only
run-only: $(BIN)
	$(BIN) matrix harness/matrices/quick.ini --out results/quick
	$(BIN) report results/quick/results.jsonl --out results/quick/report

# The serial renderer against VolPack, side by side in one process, on every
# kind of volume: MRI heads (dense scanlines), Colin27 at two resolutions, the
# CT phantom (thin shells, empty interiors), uniform noise and nested thin
# shells (sparse), one table. Every volume covers the same 180 degrees
# (--frames 60 --step 3); NAME@N takes N frames of it over that arc, fewer
# where a frame is long (512^3-class volumes) or where views below 35 dB
# each need a reference ray-cast image (Colin27: its worst views are
# explained against the ray caster; noise: every view, tens of seconds
# each). A few minutes on a quiet 2-core host.
BENCH_SERIAL := compare volpack --bench --frames 60 --step 3 \
  --dataset mri-brain-128 --dataset mri-brain-256 --dataset mri-brain-512@20 \
  --dataset colin27@20 --dataset colin27-hires@20 \
  --dataset phantom-ct-128 --dataset phantom-ct-256 --dataset phantom-ct-511@12 \
  --dataset noise-256@4 --dataset shell-256
bench-serial: $(BIN)
	@mkdir -p results/bench-serial
	$(BIN) $(BENCH_SERIAL) --csv results/bench-serial/bench-serial.csv

# Profile-guided build: instrument (build-pgo, PGO=gen), train on what the
# benchmarks do not measure (colin27, phantom-ct-256: serial, old and new, grey
# and RGB), then recompile the same objects with the profiles (PGO=use). The
# stamp's name holds the commit and a checksum of the sources, so an edit
# (committed or not) makes the next `make pgo` start again.
PGO_TRAIN := --dataset colin27 --variant serial --threads 1 --frames 40 --size 512 \
  / --dataset phantom-ct-256 --variant serial --threads 1 --frames 40 --size 512 \
  / --dataset colin27 --variant new --threads 2 --frames 30 --size 512 \
  / --dataset colin27 --variant old --threads 2 --frames 30 --size 512 \
  / --dataset phantom-ct-128 --variant serial --threads 1 --frames 20 --rgb \
  / --dataset phantom-ct-128 --variant serial --threads 1 --frames 20 --no-shading
PGO_STAMP := build-pgo/.pgo-$(GIT_COMMIT)-$(shell cat $(C_SRCS) $(CXX_SRCS) $(wildcard kernels/*.h kernels/base/*.h) $(MAIN_SRC) 2>/dev/null | cksum | cut -d' ' -f1)
pgo: $(PGO_STAMP)
$(PGO_STAMP): | $(STAMP)
	rm -rf build-pgo
	$(MAKE) --no-print-directory BUILD=build-pgo PGO=gen build-pgo/shearbench
	@set -e; echo '$(PGO_TRAIN)' | tr '/' '\n' | while read -r args; do \
	  echo "training: shearbench run $$args"; build-pgo/shearbench run $$args >/dev/null; done
	find build-pgo -name '*.o' -delete
	rm -f build-pgo/libshearbench.a build-pgo/shearbench
	$(MAKE) --no-print-directory BUILD=build-pgo PGO=use build-pgo/shearbench
	touch $@

bench-parallel: $(BIN)
	$(BIN) matrix harness/matrices/bench-parallel.ini --out results/bench-parallel
	$(BIN) report results/bench-parallel/results.jsonl --out results/bench-parallel/report

# Effects cost nothing unless asked for: unshaded vs shaded vs shaded + depth
# cue, interleaved frame by frame in one run, medians (harness/commands/sw_accuracy_cmd.c).
bench-effects: $(BIN)
	$(BIN) accuracy --effects --scene brain-volpack --frames 60 --step 3 --reps 3

# The same images at -O0, -O2 and -O2 -ffast-math: three builds of the
# library in their own folders, the shipped scenes rendered by each, then
# compared (max abs difference per image; bounds stated in the output).
FP_SCENES := brain-volpack phantom-rgb checker-hard brain-unshaded
FP_O0_BOUND ?= 0
FP_FAST_BOUND ?= 1e-4
check-fp:
	$(MAKE) --no-print-directory BUILD=$(BUILD)-fp-O0 OPT=-O0 $(BUILD)-fp-O0/shearbench
	$(MAKE) --no-print-directory BUILD=$(BUILD)-fp-O2 OPT=-O2 $(BUILD)-fp-O2/shearbench
	$(MAKE) --no-print-directory BUILD=$(BUILD)-fp-fast OPT='-O2 -ffast-math' $(BUILD)-fp-fast/shearbench
	$(MAKE) --no-print-directory BUILD=$(BUILD)-fp-base OPT=-O2 ARCH= $(BUILD)-fp-base/shearbench
	@set -e; d=$$(mktemp -d); trap 'rm -rf "$$d"' EXIT; status=0; \
	for b in O0 O2 fast base; do for s in $(FP_SCENES); do \
	  $(BUILD)-fp-$$b/shearbench render --scene $$s --frames 3 --step 40 -o "$$d/$$s-$$b-%d.exr" >/dev/null; \
	done; done; \
	for s in $(FP_SCENES); do for n in 0 1 2; do \
	  $(BUILD)-fp-O2/shearbench accuracy --diff "$$d/$$s-O0-$$n.exr" "$$d/$$s-O2-$$n.exr" --bound $(FP_O0_BOUND) || status=1; \
	  $(BUILD)-fp-O2/shearbench accuracy --diff "$$d/$$s-O2-$$n.exr" "$$d/$$s-fast-$$n.exr" --bound $(FP_FAST_BOUND) || status=1; \
	  $(BUILD)-fp-O2/shearbench accuracy --diff "$$d/$$s-O2-$$n.exr" "$$d/$$s-base-$$n.exr" --bound 0 || status=1; \
	done; done; \
	echo "check-fp: -O0 vs -O2 bound $(FP_O0_BOUND), -O2 vs -O2 -ffast-math bound $(FP_FAST_BOUND), -O2 ARCH=$(ARCH) vs ARCH= (baseline vectors) bound 0 (max abs)"; \
	exit $$status

# Simulator speed: synthetic references/s at P = 1 and 32 (full
# classification); then the real renderer's references (4-byte words) per
# host CPU second at P = 32: old and new, 10 mri-brain-256 frames on sim-dsm
# and svm, one-pass working sets on; and one mri-brain-512 frame (512^2
# image) on sim-dsm, the whole command timed (loading and classifying
# included).
# The simulator's numbers against stored checksums (tests/sim-stable.sums):
# 55 cases over every machine, old and new, P = 1/4/32, sweeps; host timing
# left out. A change meant to change simulated numbers reruns it with --update.
check-sim-stable: $(BIN)
	tests/check-sim-stable.sh $(BIN)

bench-sim: $(BIN)
	$(BIN) sim --bench --machine sim-dsm
	@set -e; for m in sim-dsm svm; do for v in old new; do \
	  echo "$$m, $$v, P = 32, mri-brain-256, 10 frames:"; \
	  $(BIN) sim --machine $$m --procs 32 --dataset mri-brain-256 --variant $$v --frames 10 | grep '^host:'; \
	done; done
	@echo "sim-dsm, new, P = 32, mri-brain-256, 10 frames, working sets 1K..16M in one pass:"
	@$(BIN) sim --machine sim-dsm --procs 32 --dataset mri-brain-256 --variant new --frames 10 --sweep-cache 1K..16M | grep '^host:'
	@echo "sim-dsm, new, P = 32, one mri-brain-512 frame, 512x512 image (the whole command):"
	@TIMEFORMAT='  whole command: %R s wall, %U s user CPU, %S s system'; \
	  time $(BIN) sim --machine sim-dsm --procs 32 --dataset mri-brain-512 --size 512 --variant new --frames 1 | grep '^host:'

# The paper's figures at the paper's scale: every harness/matrices/paper-*.ini
# into one results folder (PAPER_JOBS simulated cells at once; an interrupted
# run resumes), the report with the findings table (reports/paper.md), and
# its small parts published in reports/paper/ (harness/paper.sh).
PAPER_OUT  ?= results/paper
PAPER_JOBS ?= 2
paper: $(BIN)
	harness/paper.sh $(BIN) $(PAPER_OUT) reports/paper $(PAPER_JOBS)

# Coverage-guided fuzzing (clang, libFuzzer, ASan + UBSan): every target over
# its seed corpus, then FUZZ_SECONDS of fuzzing each; a crash, leak, UBSan
# report or timeout fails with the reproducer's path (tests/fuzz/run.sh).
# `make fuzz TARGET=name [FUZZ_SECONDS=N]` runs one (N = 0: until stopped).
FUZZ_SECONDS ?= 20
FUZZ_BIN := build-fuzz/fuzz
FUZZ_INC := -D_GNU_SOURCE $(ALL_INC) -I/usr/include/nifti -Itests/fuzz
FUZZ_CFLAGS := -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer
fuzz-build:
	$(MAKE) --no-print-directory SANITIZE=fuzzer CC=clang CXX=clang++ ARCH= build-fuzz/libshearbench.a build-fuzz/build-info.o
	@mkdir -p $(FUZZ_BIN)
	@for n in $(FUZZ_NAMES); do \
	  if [ ! $(FUZZ_BIN)/fuzz_$$n -nt tests/fuzz/fuzz_$$n.c ] || [ build-fuzz/libshearbench.a -nt $(FUZZ_BIN)/fuzz_$$n ]; then \
	    echo "clang fuzz_$$n"; \
	    clang $(FUZZ_INC) -std=c11 -O1 -g -ffp-contract=off $(FUZZ_CFLAGS) -pthread \
	      -c tests/fuzz/fuzz_$$n.c -o $(FUZZ_BIN)/fuzz_$$n.o && \
	    clang++ $(FUZZ_CFLAGS) -pthread $(FUZZ_BIN)/fuzz_$$n.o build-fuzz/build-info.o build-fuzz/libshearbench.a $(LDLIBS) \
	      -o $(FUZZ_BIN)/fuzz_$$n || exit 1; \
	  fi; done
# The seed corpora of the binary and record formats (committed; re-made
# when a loader's format changes): tests/fuzz/corpus_gen.c.
fuzz-corpus: $(BUILD)/libshearbench.a $(BUILD)/build-info.o
	@mkdir -p $(BUILD)/tests/fuzz
	$(CC) $(CPPFLAGS) $(ALL_INC) $(CFLAGS) tests/fuzz/corpus_gen.c $(BUILD)/build-info.o $(BUILD)/libshearbench.a $(LDFLAGS) $(LDLIBS) -o $(BUILD)/tests/fuzz/corpus_gen
	$(BUILD)/tests/fuzz/corpus_gen tests/fuzz/corpus
	@for f in harness/matrices/*.ini; do cp "$$f" "tests/fuzz/corpus/matrix/shipped-$$(basename $$f)"; done
	@for f in datasets/scenes/*.scene; do cp "$$f" "tests/fuzz/corpus/scene/shipped-$$(basename $$f)"; done
	@for f in machines/*.machine; do cp "$$f" "tests/fuzz/corpus/machine/shipped-$$(basename $$f)"; done
	@for f in machines/events/*.events; do cp "$$f" "tests/fuzz/corpus/events/shipped-$$(basename $$f)"; done
# Which error messages of the parsers the seed corpora reach (clang coverage).
fuzz-coverage:
	$(MAKE) --no-print-directory SANITIZE=coverage CC=clang CXX=clang++ ARCH= OPT=-O0 build-cov/libshearbench.a build-cov/build-info.o
	tests/fuzz/coverage.sh build-cov/libshearbench.a build-cov/build-info.o $(FUZZ_NAMES)
print-fuzz-inc:
	@echo $(FUZZ_INC)
print-ldlibs:
	@echo $(LDLIBS)
fuzz-smoke: fuzz-build
	tests/fuzz/run.sh $(FUZZ_BIN) $(FUZZ_SECONDS) $(FUZZ_NAMES)
fuzz: fuzz-build
	@[ -n "$(TARGET)" ] || { echo "make fuzz TARGET=name: one of $(FUZZ_NAMES)" >&2; exit 2; }
	tests/fuzz/run.sh $(FUZZ_BIN) $(if $(filter command line,$(origin FUZZ_SECONDS)),$(FUZZ_SECONDS),0) $(TARGET)

clean:
	rm -rf build build-asan build-ubsan build-tsan build-*

-include $(OBJS:.o=.d) $(BUILD)/harness/commands/main.d $(TESTS:=.d)

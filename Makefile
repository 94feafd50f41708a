# shearbench — build, install dependencies, test, run, benchmark.
#
#   make            install missing Debian packages (as root), build build/shearbench
#   make run        build, run harness/matrices/quick.ini, print tables, write the report
#   make test       build, run the whole test suite (prints "N passed, N failed")
#   make SANITIZE=address,undefined | SANITIZE=thread   sanitizer builds (own build dir)
#   make BUILD=dir  build into another folder (parallel work trees, helpers)
#   make pgo        a profile-guided build, build-pgo/shearbench (trained on
#                   colin27 and the CT phantom, PGO_TRAIN below)

SHELL := /bin/bash
CC    ?= cc
CXX   ?= c++

# Debian packages the suite needs; `make deps` installs the missing ones.
DEB_PACKAGES := build-essential pkg-config libvolpack1-dev mricron-data \
  libopenexr-dev libopenimageio-dev libpfm4-dev libhwloc-dev libniftiio-dev \
  libznz-dev libjansson-dev libinih-dev libcmocka-dev libnuma-dev zlib1g-dev \
  gnuplot-nox chromium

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
else
  $(error unknown SANITIZE='$(SANITIZE)': use address,undefined | address | undefined | thread)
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
            -Wvla -Wformat=2 -Wpointer-arith -Wcast-align -Wundef
CPPFLAGS += -D_GNU_SOURCE -Ikernels -Iharness -Idatasets -Imachines -Ireports \
            -I/usr/include/nifti
GIT_COMMIT := $(shell git rev-parse --short HEAD 2>/dev/null || echo unknown)
CPPFLAGS += -DSW_GIT_COMMIT='"$(GIT_COMMIT)"' -DSW_BUILD_FLAGS='"$(strip $(OPT) $(ARCH) $(SANFLAGS) $(PGOFLAGS))"'
CFLAGS   += -std=c11 $(OPT) $(ARCH) -ffp-contract=off -g $(WARN) $(SANFLAGS) $(PGOFLAGS) -pthread
CXXFLAGS += -std=c++17 $(OPT) -g -Wall -Wextra $(SANFLAGS) $(PGOFLAGS) -pthread \
            $(shell pkg-config --cflags OpenImageIO 2>/dev/null)
PKGS     := OpenEXR OpenImageIO hwloc jansson inih numa zlib
LDLIBS   += $(shell pkg-config --libs $(PKGS) 2>/dev/null) -lniftiio -lznz \
            -lpfm -lvolpack -lm -lstdc++
LDFLAGS  += $(SANFLAGS) $(PGOFLAGS) -pthread

MODULE_DIRS := kernels harness datasets machines reports
C_SRCS   := $(filter-out harness/main.c,$(wildcard $(addsuffix /*.c,$(MODULE_DIRS))))
CXX_SRCS := $(wildcard $(addsuffix /*.cc,$(MODULE_DIRS)))
OBJS     := $(C_SRCS:%.c=$(BUILD)/%.o) $(CXX_SRCS:%.cc=$(BUILD)/%.o)
TEST_SRCS:= $(wildcard tests/test_*.c)
TESTS    := $(TEST_SRCS:tests/%.c=$(BUILD)/tests/%)
BIN      := $(BUILD)/shearbench
STAMP    := $(BUILD)/.deps-ok

.PHONY: all deps run test check-tsan bench-serial bench-parallel bench-sim bench-effects check-fp pgo clean
all: $(BIN)

# Dependencies: install what is missing (root), or say the one line to run.
deps: $(STAMP)
$(STAMP):
	@missing=$$(for p in $(DEB_PACKAGES); do \
	    dpkg-query -W -f='$${Status}\n' $$p 2>/dev/null | grep -q '^install ok installed' || echo $$p; done); \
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
	@mkdir -p $(BUILD) && touch $@

$(BUILD)/%.o: %.c | $(STAMP)
	@mkdir -p $(dir $@)
	$(CC) $(CPPFLAGS) $(CFLAGS) -MMD -MP -c $< -o $@

$(BUILD)/%.o: %.cc | $(STAMP)
	@mkdir -p $(dir $@)
	$(CXX) $(CPPFLAGS) $(CXXFLAGS) -MMD -MP -c $< -o $@

$(BUILD)/libshearbench.a: $(OBJS)
	@rm -f $@
	ar rcs $@ $^

$(BIN): $(BUILD)/harness/main.o $(BUILD)/libshearbench.a
	$(CC) $(LDFLAGS) $^ $(LDLIBS) -o $@

$(BUILD)/tests/%: tests/%.c $(BUILD)/libshearbench.a tests/sw_test.h tests/sw_test_fs.h | $(STAMP)
	@mkdir -p $(dir $@)
	$(CC) $(CPPFLAGS) -Itests $(CFLAGS) $< $(BUILD)/libshearbench.a $(LDFLAGS) $(LDLIBS) -lcmocka -o $@

test: $(BIN) $(TESTS)
	@BUILD=$(BUILD) tests/run.sh $(TESTS)

# The thread team under ThreadSanitizer: the determinism matrix of the
# variants (tests/test_variants.c) in a TSan build of its own.
check-tsan:
	$(MAKE) SANITIZE=thread build-tsan/tests/test_variants
	TSAN_OPTIONS="halt_on_error=1 second_deadlock_stack=1" tests/run.sh build-tsan/tests/test_variants

run: $(BIN)
	$(BIN) matrix harness/matrices/quick.ini --out results/quick
	$(BIN) report results/quick/results.jsonl --out results/quick/report

# The serial renderer against VolPack, side by side in one process, on every
# kind of volume: MRI heads (dense scanlines), Colin27 at two resolutions, the
# CT phantom (thin shells, empty interiors), uniform noise and nested thin
# shells (sparse), one table. Every volume covers the same 180 degrees
# (--frames 60 --step 3); NAME@N takes N frames of it over that arc, fewer
# where a frame is long (512^3-class volumes) or where views below 35 dB
# each need a reference ray-cast image (Colin27: its worst views are
# explained against the ray caster). A few minutes on a quiet 2-core host.
BENCH_SERIAL := compare volpack --bench --frames 60 --step 3 \
  --dataset mri-brain-128 --dataset mri-brain-256 --dataset mri-brain-512@20 \
  --dataset colin27@20 --dataset colin27-hires@20 \
  --dataset phantom-ct-128 --dataset phantom-ct-256 --dataset phantom-ct-511@12 \
  --dataset noise-256@30 --dataset shell-256
bench-serial: $(BIN)
	$(BIN) $(BENCH_SERIAL)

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
PGO_STAMP := build-pgo/.pgo-$(GIT_COMMIT)-$(shell cat $(C_SRCS) $(CXX_SRCS) kernels/*.h harness/main.c 2>/dev/null | cksum | cut -d' ' -f1)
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
# cue, interleaved frame by frame in one run, medians (harness/sw_accuracy_cmd.c).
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
# classification), then one mri-brain-256 frame at P = 32 on sim-dsm.
bench-sim: $(BIN)
	$(BIN) sim --bench --machine sim-dsm
	$(BIN) sim --machine sim-dsm --procs 32 --dataset mri-brain-256 --variant new --frames 1

clean:
	rm -rf build build-asan build-ubsan build-tsan build-*

-include $(OBJS:.o=.d) $(BUILD)/harness/main.d

# vgfc: vision-guided force control. One non-recursive Makefile.
#
#   make                  build build/$(BOARD)/vgfc (BOARD=sim by default) and the host tools
#   make BOARD=irb2000    build the real cell's firmware
#   make test             install what is missing, build, run every test tier
#   make check            the edit loop: build what changed and run the fast tier (tests/unit)
#   make run              install what is missing, build, run the thesis experiment on the sim cell
#   make bench            build and run build/bench/vgfc-bench (Google Benchmark flags pass via BENCH_ARGS)
#   make deps             install the Debian packages the project needs
#   make deb BOARD=irb2000   the cell's Debian package (packaging/deb.mk, docs/deployment.md)
#   make clean            remove build/
#   CROSS=aarch64-linux-gnu-   any of these for another architecture (packaging/cross.mk)
#
# Boards are discovered from board/*/board.mk: adding a board is adding a folder.
# Layout of the outputs:
#   build/obj/...            the objects (src, hal, board, tools), shared by every board
#   build/lib/libvgfc.a      the controller (src/), hardware-free
#   build/<board>/vgfc       the firmware of one board
#   build/tools/vgfc-*       host tools
#   build/test/...           the tests' own objects and binaries (VGFC_TEST_BUILD)
#   build/bench/vgfc-bench   the benchmarks
#
# One flavour of objects: the tests link the very objects the cell runs. The firmware keeps
# its assertions (an assertion failure ends the process, and the drives stop on the lost
# heartbeat), so there is no separate release build to drift from what was tested.

# A cross build (CROSS=<triplet>-) runs this Makefile again in its own tree: the outer make only
# hands its goals over (packaging/cross.mk), the inner one swaps the toolchain below.
ifeq ($(if $(CROSS),$(CROSS_TREE),1),)
include packaging/cross.mk
else

BOARD ?= sim
BOARDS := $(sort $(patsubst board/%/board.mk,%,$(wildcard board/*/board.mk)))
ifeq ($(filter $(BOARD),$(BOARDS)),)
$(error BOARD=$(BOARD) is not a board folder; the boards are: $(BOARDS))
endif

NPROC := $(shell nproc 2>/dev/null || echo 2)
# V=1 shows the full commands.
ifeq ($(V),1)
Q :=
say = @true
else
Q := @
say = @printf '  %-6s %s\n' $(1) $(2)
endif
# ccache, when installed (`make deps` installs it), makes a rebuild of unchanged sources free;
# CCACHE= turns it off.
CCACHE ?= $(shell command -v ccache 2>/dev/null)
CXX := $(strip $(CCACHE) g++)
CLANGXX := $(strip $(CCACHE) clang++)

# Our code is warning-free; Eigen, OpenCV and the rest come in as system headers.
# GCC 12's -Wmaybe-uninitialized reports Eigen's fixed-size decompositions inlined into our code
# (a known false positive that -isystem cannot silence), so that one check is off.
WARN := -Wall -Wextra -Wpedantic -Wshadow -Werror -Wno-maybe-uninitialized
SYSINC := -isystem /usr/include/eigen3 -isystem /usr/include/opencv4
CPPFLAGS_ALL := -Isrc -I. $(SYSINC)
# Line tables and function names (-g1): enough for a backtrace, perf and a sanitizer's report, at
# about half the compile time of full debug information over Eigen's templates. `make DEBUG=-g`
# (after `make clean`) for a debugger's view of variables.
DEBUG ?= -g1
CXXFLAGS_ALL := -std=c++20 -O2 $(DEBUG) -fno-omit-frame-pointer $(WARN) -MMD -MP
# EIGEN_RUNTIME_NO_MALLOC lets a test forbid Eigen allocations in a scope; it costs nothing unless
# a scope does. VGFC_TEST_BUILD (tests only) turns the process-wide allocation counter on.
OBJ_FLAGS := -DEIGEN_RUNTIME_NO_MALLOC
TEST_FLAGS := -DVGFC_TEST_BUILD -DEIGEN_RUNTIME_NO_MALLOC

OPENCV_LIBS := -lopencv_calib3d -lopencv_imgproc -lopencv_imgcodecs -lopencv_core
LDLIBS_ALL := -lpthread
# The camera libraries: libdc1394 (IIDC) and Aravis (GenICam), whose GLib headers come in as
# system headers like the rest. Only hal/aravis includes Aravis.
ARAVIS_CFLAGS := $(patsubst -I%,-isystem %,$(shell pkg-config --cflags aravis-0.8 2>/dev/null))
ARAVIS_LIBS := $(shell pkg-config --libs aravis-0.8 2>/dev/null)
CAMERA_LIBS := -ldc1394 $(ARAVIS_LIBS)
ifneq ($(CROSS),)
include packaging/cross.mk
endif

# ---- source sets --------------------------------------------------------------------------
# The controller library: every module of src/ (missions one level deeper) and hal/common, the
# hardware-side code every board shares (board file, YUV, the HAL's names). The entry point and
# the heap guard are linked explicitly. The layers depend downwards only (tools/check-layers),
# so the libraries link in one order: a board's HAL parts, then the controller.
ENTRY_SRC := src/firmware/main.cpp
HEAP_SRC := src/base/heap_guard.cpp
CORE_SRCS := $(filter-out $(ENTRY_SRC) $(HEAP_SRC),$(wildcard src/*/*.cpp src/*/*/*.cpp)) $(wildcard hal/common/*.cpp)
HAL_PARTS := $(filter-out common,$(sort $(notdir $(patsubst %/,%,$(dir $(wildcard hal/*/*.cpp))))))
hal_srcs = $(wildcard $(addprefix hal/,$(addsuffix /*.cpp,$(1))))

# Each board.mk sets BOARD_HAL (the hal/ folders it uses) and may set BOARD_LDLIBS.
BOARD_HAL :=
BOARD_LDLIBS :=
include board/$(BOARD)/board.mk
BOARD_SRCS := $(wildcard board/$(BOARD)/*.cpp) $(call hal_srcs,null $(BOARD_HAL))

TOOL_NAMES := $(sort $(notdir $(patsubst %/,%,$(dir $(wildcard tools/*/main.cpp)))))
TOOL_BINS := $(addprefix build/tools/vgfc-,$(TOOL_NAMES))
# The tools' code without their main(), for the tests that drive a tool's command in-process.
TOOL_LIB_SRCS := $(filter-out tools/%/main.cpp,$(wildcard tools/*/*.cpp))
# The test tiers: unit (fast, `make check`), slow (statistical studies and long closed-loop runs
# of one module), integration (missions and binaries end to end); fuzz below.
UNIT_SRCS := $(wildcard tests/unit/test_*.cpp)
SLOW_SRCS := $(wildcard tests/slow/test_*.cpp)
INTEG_SRCS := $(wildcard tests/integration/test_*.cpp)
BENCH_SRCS := $(wildcard tests/bench/*.cpp)
TEST_SUPPORT_SRCS := $(wildcard tests/support/*.cpp)

obj = $(patsubst %.cpp,build/obj/%.o,$(1))
tobj = $(patsubst %.cpp,build/test/obj/%.o,$(1))

CORE_LIB := build/lib/libvgfc.a
HOSTHAL_LIB := build/lib/libvgfc-hal.a
TOOLS_LIB := build/lib/libvgfc-tools.a
TEST_LIB := build/test/libvgfc-test.a
FIRMWARE := build/$(BOARD)/vgfc
UNIT_BINS := $(patsubst tests/unit/%.cpp,build/test/unit/%,$(UNIT_SRCS))
SLOW_BINS := $(patsubst tests/slow/%.cpp,build/test/slow/%,$(SLOW_SRCS))
INTEG_BINS := $(patsubst tests/integration/%.cpp,build/test/integration/%,$(INTEG_SRCS))
BENCH_BIN := build/bench/vgfc-bench

.PHONY: all firmware tools tests bench bench-build test test-build check run deps clean boards fuzz fuzz-run soak
.DEFAULT_GOAL := all

all: firmware tools
firmware: $(FIRMWARE)
tools: $(TOOL_BINS)
boards:
	@echo $(BOARDS)

# ---- objects -----------------------------------------------------------------------
build/obj/hal/aravis/%.o build/test/obj/hal/aravis/%.o: CPPFLAGS_ALL += $(ARAVIS_CFLAGS)
build/obj/%.o: %.cpp
	@mkdir -p $(@D)
	$(call say,CXX,$<)
	$(Q)$(CXX) $(CPPFLAGS_ALL) $(OBJ_FLAGS) $(CXXFLAGS_ALL) -c $< -o $@

$(CORE_LIB): $(call obj,$(CORE_SRCS))
	@mkdir -p $(@D)
	@rm -f $@
	$(call say,AR,$@)
	$(Q)ar rcs $@ $^

# Every host-buildable HAL part, for the tools and the benchmarks.
$(HOSTHAL_LIB): $(call obj,$(call hal_srcs,$(HAL_PARTS)))
	@mkdir -p $(@D)
	@rm -f $@
	$(call say,AR,$@)
	$(Q)ar rcs $@ $^

# Every board's board.json is compiled into its board.o as a raw string literal
# (build/gen/board/<name>/board_json.inc, included by board/<name>/board.cpp).
build/gen/board/%/board_json.inc: board/%/board.json
	@mkdir -p $(@D)
	@{ printf 'R"vgfcjson('; cat $<; printf ')vgfcjson"\n'; } > $@
$(foreach b,$(BOARDS),$(eval build/obj/board/$(b)/board.o: build/gen/board/$(b)/board_json.inc))

$(FIRMWARE): board/$(BOARD)/board.mk $(call obj,$(ENTRY_SRC) $(HEAP_SRC) $(BOARD_SRCS)) $(CORE_LIB)
	@mkdir -p $(@D)
	$(call say,LINK,$@)
	$(Q)$(CXX) -o $@ $(call obj,$(ENTRY_SRC) $(HEAP_SRC) $(BOARD_SRCS)) $(CORE_LIB) $(BOARD_LDLIBS) $(LDLIBS_ALL)

$(TOOLS_LIB): $(call obj,$(TOOL_LIB_SRCS))
	@mkdir -p $(@D)
	@rm -f $@
	$(call say,AR,$@)
	$(Q)ar rcs $@ $^

# A tool is tools/<name>/*.cpp; it may use the controller library, the host HAL and OpenCV.
# It links the heap guard, as the firmware does, so that it can count allocations (it never
# seals). Objects are never deleted as intermediates (a failed link must not cost a recompile).
.SECONDARY:
.SECONDEXPANSION:
build/tools/vgfc-%: $$(call obj,$$(wildcard tools/$$*/*.cpp) $(HEAP_SRC)) $(CORE_LIB) $(HOSTHAL_LIB)
	@mkdir -p $(@D)
	$(call say,LINK,$@)
	$(Q)$(CXX) -o $@ $(filter %.o,$^) $(HOSTHAL_LIB) $(CORE_LIB) -Wl,--as-needed $(OPENCV_LIBS) $(CAMERA_LIBS) $(LDLIBS_ALL)

# ---- test objects and binaries ------------------------------------------------------------
build/test/obj/%.o: %.cpp
	@mkdir -p $(@D)
	$(call say,CXX-T,$<)
	$(Q)$(CXX) $(CPPFLAGS_ALL) -Itests $(TEST_FLAGS) $(CXXFLAGS_ALL) -c $< -o $@

# The test support code (tests/support: harnesses and test-only models), for the tests and the
# benchmarks; the controller and the HAL come from the shared libraries.
$(TEST_LIB): $(call tobj,$(TEST_SUPPORT_SRCS))
	@mkdir -p $(@D)
	@rm -f $@
	$(call say,AR,$@)
	$(Q)ar rcs $@ $^

# ViSP's vpDot2 (libvisp-blob-dev), which the real-sequence tests and benchmarks compare the
# tracker against (tests/support/visp_dot2): built in when its headers are there (make deps
# installs them), a stub that makes those tests skip otherwise (and in a cross build, whose
# target has no ViSP). ViSP 3.5's headers are C++17.
VISP_INC := /usr/include/x86_64-linux-gnu
ifneq ($(if $(CROSS),,$(wildcard $(VISP_INC)/visp3/blob/vpDot2.h)),)
VISP_LIBS := -lvisp_blob -lvisp_core
build/test/obj/tests/support/visp_dot2.o: CXXFLAGS_ALL += -std=c++17 -DVGFC_HAVE_VISP -isystem $(VISP_INC)
endif

TEST_LINK := $(call tobj,$(HEAP_SRC)) $(TEST_LIB) $(TOOLS_LIB) $(HOSTHAL_LIB) $(CORE_LIB)
TEST_LINK_ARGS := $(TEST_LINK)
TEST_LDLIBS := -Wl,--as-needed $(OPENCV_LIBS) $(VISP_LIBS) $(CAMERA_LIBS) -lgtest -lgtest_main $(LDLIBS_ALL)
define link-test
	@mkdir -p $(@D)
	$(call say,LINK,$@)
	$(Q)$(CXX) -o $@ $< $(TEST_LINK_ARGS) $(TEST_LDLIBS)
endef
build/test/unit/%: build/test/obj/tests/unit/%.o $(TEST_LINK)
	$(link-test)
build/test/slow/%: build/test/obj/tests/slow/%.o $(TEST_LINK)
	$(link-test)
build/test/integration/%: build/test/obj/tests/integration/%.o $(TEST_LINK)
	$(link-test)

# A preload that fails one allocation of a program on request (the no-escape tests).
FAIL_ALLOC_LIB := build/test/libfailalloc.so
$(FAIL_ALLOC_LIB): tests/support/fail_alloc.c
	@mkdir -p $(@D)
	$(call say,CC,$<)
	$(Q)gcc -std=c11 -O1 -Wall -Wextra -Werror -shared -fPIC -o $@ $< -ldl

tests: $(UNIT_BINS) $(SLOW_BINS) $(INTEG_BINS) $(FAIL_ALLOC_LIB)

$(call obj,$(BENCH_SRCS)): CPPFLAGS_ALL += -Itests
$(BENCH_BIN): $(call obj,$(BENCH_SRCS) $(HEAP_SRC)) $(TEST_LIB) $(TOOLS_LIB) $(CORE_LIB) $(HOSTHAL_LIB)
	@mkdir -p $(@D)
	$(call say,LINK,$@)
	$(Q)$(CXX) -o $@ $(filter %.o,$^) $(TEST_LIB) $(TOOLS_LIB) $(HOSTHAL_LIB) $(CORE_LIB) -Wl,--as-needed $(OPENCV_LIBS) $(VISP_LIBS) $(CAMERA_LIBS) -lbenchmark $(LDLIBS_ALL)

bench-build: $(BENCH_BIN)

# ---- fuzzing ------------------------------------------------------------------------------
# libFuzzer targets under AddressSanitizer and UBSan (clang): the console's command parser
# (tests/fuzz/fuzz_console.cpp) and the file readers of src/io and the scene
# (tests/fuzz/fuzz_<reader>.cpp: scene, calib, board, target, poses, pgm). The readers' code is
# compiled once, instrumented, into build/fuzz/libvgfc-fuzz.a; a target links what it uses.
# `make fuzz` builds them; `make fuzz-run` runs each FUZZ_SECONDS (30) from its seeds;
# `make test` runs each over its seeds once, a regression test of every input kept
# (tests/fuzz/check_fuzz).
FUZZ_READERS := scene calib board target poses pgm
FUZZ_BIN := build/fuzz/fuzz_console
FUZZ_BINS := $(FUZZ_BIN) $(addprefix build/fuzz/fuzz_,$(FUZZ_READERS))
FUZZ_CONSOLE_SRCS := tests/fuzz/fuzz_console.cpp $(wildcard src/console/*.cpp) src/base/params.cpp
FUZZ_LIB_SRCS := $(wildcard src/io/*.cpp src/math/*.cpp src/camera/*.cpp src/cell/*.cpp src/robot/*.cpp) \
                 src/calib/target.cpp src/calib/system.cpp src/calib/zhang.cpp src/calib/least_squares.cpp \
                 src/calib/parameters.cpp hal/sim/scene.cpp $(wildcard hal/common/*.cpp)
FUZZ_LIB := build/fuzz/libvgfc-fuzz.a
FUZZ_WARN := -Wall -Wextra -Wpedantic -Wshadow -Werror
FUZZ_FLAGS := -std=c++20 -O1 -g -fsanitize=fuzzer,address,undefined -fno-sanitize-recover=undefined $(FUZZ_WARN)
FUZZ_OBJ_FLAGS := -std=c++20 -O1 -g -fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined \
                  $(FUZZ_WARN) -MMD -MP
FUZZ_SECONDS ?= 30
$(FUZZ_BIN): $(FUZZ_CONSOLE_SRCS) $(wildcard src/console/*.hpp src/base/*.hpp) hal/serial.hpp
	@mkdir -p $(@D)
	$(call say,FUZZ,$@)
	$(Q)$(CLANGXX) $(CPPFLAGS_ALL) $(FUZZ_FLAGS) $(FUZZ_CONSOLE_SRCS) -o $@

build/fuzz/obj/%.o: %.cpp
	@mkdir -p $(@D)
	$(call say,CXX-F,$<)
	$(Q)$(CLANGXX) $(CPPFLAGS_ALL) -Itests $(FUZZ_OBJ_FLAGS) -c $< -o $@
$(FUZZ_LIB): $(patsubst %.cpp,build/fuzz/obj/%.o,$(FUZZ_LIB_SRCS))
	@rm -f $@
	$(call say,AR,$@)
	$(Q)ar rcs $@ $^
build/fuzz/fuzz_%: build/fuzz/obj/tests/fuzz/fuzz_%.o $(FUZZ_LIB)
	$(call say,FUZZ,$@)
	$(Q)$(CLANGXX) $(FUZZ_FLAGS) $< $(FUZZ_LIB) -o $@ $(LDLIBS_ALL)

fuzz: $(FUZZ_BINS)
fuzz-run: $(FUZZ_BINS)
	@FUZZ_DIR=build/fuzz FUZZ_SECONDS=$(FUZZ_SECONDS) tests/fuzz/check_fuzz

# ---- the user-facing targets --------------------------------------------------------------
deps:
	@tools/install-deps $(if $(CROSS),--cross $(CROSS_TRIPLET))

test: deps
	@tools/check-layers
	@$(MAKE) --no-print-directory -j$(NPROC) test-build fuzz
	@$(MAKE) --no-print-directory deb-for-tests
	@FUZZ_DIR=build/fuzz FUZZ_SECONDS=0 tools/run-tests tests/tools/check_layers_selftest tests/tools/check_cross_compare tests/fuzz/check_fuzz $(PACKAGE_TESTS) $(INTEG_BINS) $(SLOW_BINS) $(UNIT_BINS)

# The edit loop: the layer check, then only the fast tier is built (what changed) and run.
# (With CROSS=..., packaging/cross.mk's check runs that tier under the emulator.)
ifeq ($(CROSS),)
check:
	@tools/check-layers
	@$(MAKE) --no-print-directory -j$(NPROC) $(UNIT_BINS)
	@tools/run-tests $(UNIT_BINS)
endif

test-build: all tests
	@$(MAKE) --no-print-directory BOARD=irb2000 firmware

run: deps
	@$(MAKE) --no-print-directory -j$(NPROC) all
	@tools/run-mission

bench: deps
	@$(MAKE) --no-print-directory -j$(NPROC) bench-build
	$(BENCH_BIN) $(BENCH_ARGS)

# The soak (tests/soak/soak.py, not part of make test): one simulated hour of the hold mission,
# then a draw; flat RSS and descriptors, no allocation after the seal, no deadline miss.
# SOAK_HOLD_S shortens or lengthens the hold.
SOAK_HOLD_S ?= 3600
soak: deps
	@$(MAKE) --no-print-directory -j$(NPROC) all
	@/usr/bin/python3 tests/soak/soak.py --hold-s $(SOAK_HOLD_S)

clean:
	rm -rf build

include packaging/version.mk packaging/deb.mk

# build/cross holds the cross trees, whose dependency files name their own objects.
-include $(shell find build/ -path build/cross -prune -o -name '*.d' -type f -print 2>/dev/null)
endif

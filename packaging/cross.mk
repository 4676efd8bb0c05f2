# Cross builds: `make ... CROSS=aarch64-linux-gnu-` (docs/deployment.md, "ARM").
#
# The cross build is this same Makefile run again in build/cross/<triplet>/.tree/, a mirror of
# the tree (symbolic links to the sources) whose build/ is build/cross/<triplet>/: every output
# keeps its usual name under that folder (build/cross/aarch64-linux-gnu/irb2000/vgfc,
# .../tools/vgfc-calibrate, .../test/unit/...), and host and cross objects never mix. The
# sources stay apart from the outputs (build/tools/ is not tools/), and their relative paths are
# the host's, so ccache's entries are shared with every tree. The outer make only makes the mirror and hands over its
# goals; the inner one (CROSS_TREE=1) swaps the toolchain:
#   - Debian's cross compiler $(CROSS)g++ (g++-aarch64-linux-gnu), through ccache;
#   - the headers of the host's -dev packages for what is architecture-independent (Eigen,
#     nlohmann-json, GoogleTest, libdc1394, OpenCV's): Debian's cross compiler searches
#     /usr/include after its own sysroot, so the target's C library headers come first;
#   - the target's libraries from Debian's multiarch folder /usr/lib/<triplet>/ (`make deps
#     CROSS=...` adds the architecture and installs them). OpenCV is linked by its runtime
#     sonames: the arm64 -dev packages of calib3d cannot be installed beside the amd64 ones
#     (their dependency chain through highgui and GDAL is not co-installable);
#   - the tests run through the user-mode emulator qemu-<arch> (TEST_EMULATOR, tools/run-tests).

CROSS_TRIPLET := $(patsubst %-,%,$(CROSS))
CROSS_ARCH := $(firstword $(subst -, ,$(CROSS_TRIPLET)))
CROSS_DIR := build/cross/$(CROSS_TRIPLET)
CROSS_SRC := $(CROSS_DIR)/.tree

ifneq ($(CROSS_TREE),1)
# ---- the outer make: the mirror, then the same goals inside it ----------------------------
CROSS_GOALS := $(or $(MAKECMDGOALS),all)
ifeq ($(CROSS_GOALS),clean)
clean:
	rm -rf $(CROSS_DIR)
else
.PHONY: $(CROSS_GOALS) cross-tree
$(CROSS_GOALS): cross-tree
	@:
cross-tree:
	@mkdir -p $(CROSS_SRC)
	@for f in Makefile src hal board tests tools packaging docs; do ln -sfn ../../../../$$f $(CROSS_SRC)/$$f; done
	@ln -sfn .. $(CROSS_SRC)/build
	@$(MAKE) --no-print-directory -C $(CROSS_SRC) CROSS=$(CROSS) CROSS_TREE=1 $(MAKECMDGOALS)
endif

else
# ---- the inner make: the cross toolchain ----------------------------------------------------
CXX := $(strip $(CCACHE) $(CROSS)g++)
CROSS_LIBDIR := /usr/lib/$(CROSS_TRIPLET)
cross_soname = $(shell ls $(CROSS_LIBDIR)/lib$(1).so.* 2>/dev/null | grep -E '\.so\.[0-9]+$$' | head -n1)
OPENCV_LIBS := $(foreach l,calib3d imgproc core,$(call cross_soname,opencv_$(l)))
# Aravis the same way (its arm64 -dev package would pull a second GLib -dev and upgrade host
# packages). GLib's headers are the host's: the type sizes and byte order of its glibconfig.h
# are the same on x86-64 and arm64 (both LP64, little-endian); its va_list copy macro differs,
# and hal/aravis does not use it.
ARAVIS_LIBS := $(foreach l,aravis-0.8 gio-2.0 gobject-2.0 glib-2.0,$(call cross_soname,$(l)))
CAMERA_LIBS := -ldc1394 $(ARAVIS_LIBS)
export TEST_EMULATOR := qemu-$(CROSS_ARCH)
# make check CROSS=...: the hardware-free unit tests under the emulator, then the thesis
# experiment on both architectures and the comparison of their results (tools/cross-compare).
CROSS_HOST_TREE := ../../../..
.PHONY: check
check: deps
	@$(MAKE) --no-print-directory -j$(NPROC) all $(UNIT_BINS)
	@tools/run-tests $(UNIT_BINS)
	@$(MAKE) --no-print-directory -C $(CROSS_HOST_TREE) -j$(NPROC) all
	@cd $(CROSS_HOST_TREE) && CROSS_TRIPLET=$(CROSS_TRIPLET) TEST_EMULATOR=$(TEST_EMULATOR) tools/cross-compare

ifeq ($(filter deps,$(MAKECMDGOALS)),)
ifeq ($(shell command -v $(CROSS)g++),)
$(error CROSS=$(CROSS): no $(CROSS)g++; `make deps CROSS=$(CROSS)` installs the cross compiler and the $(CROSS_ARCH) libraries)
endif
ifneq ($(words $(OPENCV_LIBS)),3)
$(error CROSS=$(CROSS): the $(CROSS_ARCH) OpenCV libraries are not in $(CROSS_LIBDIR); `make deps CROSS=$(CROSS)` installs them)
endif
ifneq ($(words $(ARAVIS_LIBS)),4)
$(error CROSS=$(CROSS): the $(CROSS_ARCH) Aravis and GLib libraries are not in $(CROSS_LIBDIR); `make deps CROSS=$(CROSS)` installs them)
endif
endif
endif

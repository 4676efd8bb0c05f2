# ---- make deb BOARD=irb2000: the cell's Debian package (docs/deployment.md) ----------------
# build/deb/<package>_<version>_<arch>.deb (build/cross/<triplet>/deb/... for CROSS=...), made
# by packaging/build-deb from the board's firmware and the tools the cell needs. A board names
# its package in board.mk (BOARD_PACKAGE); the simulated cell has none.
# tests/package/check_deb installs it into a scratch root and checks it (make test).
DEB_TOOLS := build/tools/vgfc-calibrate build/tools/vgfc-can-up
DEB_ARCH = $(shell dpkg-architecture $(if $(CROSS),-t $(CROSS_TRIPLET)) -qDEB_HOST_ARCH 2>/dev/null)
DEB_FILE = build/deb/$(BOARD_PACKAGE)_$(VGFC_VERSION)_$(DEB_ARCH).deb

.PHONY: deb deb-build
deb: deps
	@$(MAKE) --no-print-directory -j$(NPROC) deb-build

deb-build: $(FIRMWARE) $(DEB_TOOLS)
	$(if $(BOARD_PACKAGE),,$(error make deb: board $(BOARD) names no package (BOARD_PACKAGE in board/$(BOARD)/board.mk); BOARD=irb2000 does))
	$(call say,DEB,$(DEB_FILE))
	$(Q)packaging/build-deb --board $(BOARD) --package $(BOARD_PACKAGE) --version $(VGFC_VERSION) --arch $(DEB_ARCH) \
	    --firmware $(FIRMWARE) --tools "$(DEB_TOOLS)" --out build/deb $(if $(CROSS),--cross $(CROSS)) >/dev/null

# make test builds the package of the real cell once everything else is built (a make of its
# own beside the build would write the same libraries at the same time) and checks it
# (tests/package/check_deb).
.PHONY: deb-for-tests
deb-for-tests:
	@$(MAKE) --no-print-directory BOARD=irb2000 deb-build
PACKAGE_TESTS := tests/package/check_deb

# The Lund cell: ABB IRB 2000 drives on SocketCAN, JR3 PCI, two IIDC cameras via libdc1394,
# e-stop line and gripper valve on GPIO, a serial console.
BOARD_HAL := posix socketcan jr3 dc1394
BOARD_LDLIBS := -ldc1394

# The board file is compiled in: board.json becomes a raw string literal.
build/obj/board/irb2000/board.o: build/gen/board/irb2000/board_json.inc
build/gen/board/irb2000/board_json.inc: board/irb2000/board.json
	@mkdir -p $(@D)
	@{ printf 'R"vgfcjson('; cat $<; printf ')vgfcjson"\n'; } > $@

# rps3's LinuxCNC modules: rps3kins (kinematics), rps3ccpm (controller),
# rps3leg (simulated leg drives), each linked with the no_std static
# library librps3_ffi.a by LinuxCNC's own Makefile.modinc.
#   make            build the .so modules here
#   make install    copy them to LinuxCNC's module directory (root)
# The top-level `make linuxcnc` builds the library first.
MODINC ?= /usr/share/linuxcnc/Makefile.modinc
RPS3_LIB ?= ../../../target/c-host/release/librps3_ffi.a

obj-m += rps3kins.o rps3ccpm.o rps3leg.o
rps3kins-objs := rps3kins.o librps3_ffi.a
rps3ccpm-objs := rps3ccpm.o librps3_ffi.a
rps3leg-objs := rps3leg.o librps3_ffi.a

include $(MODINC)
EXTRA_CFLAGS += -I../include -Wall -Werror

librps3_ffi.a: $(RPS3_LIB)
	cp $< $@

rps3kins.o rps3ccpm.o rps3leg.o: rps3hal.h ../include/rps3.h

clean:
	rm -f *.o *.so *.tmp *.sym *.ver librps3_ffi.a

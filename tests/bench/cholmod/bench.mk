# The CHOLMOD bench's binaries (tests/bench/cholmod.sh), in their own directory:
# sf-run with the solve dump compiled in (-DSF_DUMP_SOLVES, see
# common/integrators/overdamped.c), and the bench program linked with CHOLMOD.
# Nothing of the normal build (build/, bin/) is read or written.
#   make -f tests/bench/cholmod/bench.mk [B=build/bench-cholmod]
include config.mk
B ?= build/bench-cholmod
CHOLMOD_CFLAGS ?= -I/usr/include/suitesparse
CHOLMOD_LIBS   ?= -lcholmod -lsuitesparseconfig
LIB_SRC := $(sort $(wildcard common/*.c common/effects/*.c common/flows/*.c common/integrators/*.c))
LIB_OBJ := $(LIB_SRC:%.c=$(B)/%.o)
HDRS    := $(wildcard common/*.h common/effects/*.h common/flows/*.h common/integrators/*.h)

all: $(B)/sf-run $(B)/bench
$(B)/%.o: %.c $(HDRS) config.mk
	@mkdir -p $(@D)
	$(CC) $(CPPFLAGS) -DSF_DUMP_SOLVES $(CFLAGS) -c $< -o $@
$(B)/libsf.a: $(LIB_OBJ)
	@rm -f $@
	ar rcs $@ $^
$(B)/sf-run: tools/sf-run.c $(B)/libsf.a
	$(CC) $(CPPFLAGS) -DSF_DUMP_SOLVES $(CFLAGS) $< $(B)/libsf.a $(LDLIBS) -o $@
$(B)/bench: tests/bench/cholmod/bench.c
	$(CC) -O3 -g -std=c11 -Wall -Wextra $(CHOLMOD_CFLAGS) $< $(CHOLMOD_LIBS) -lm -o $@

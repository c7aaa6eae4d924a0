# Build configuration for sf. Override on the command line: make CC=clang PREFIX=/opt/sf
PREFIX   ?= /usr/local
DESTDIR  ?=
CC       ?= cc
HDF5_CFLAGS ?= $(shell pkg-config --cflags hdf5 2>/dev/null || echo -I/usr/include/hdf5/serial)
HDF5_LIBS   ?= $(shell pkg-config --libs hdf5 2>/dev/null || echo -L/usr/lib/x86_64-linux-gnu/hdf5/serial -lhdf5)
WARN     = -Wall -Wextra -Wpedantic -Wshadow -Wmissing-prototypes
CFLAGS   ?= -O3 -g
CFLAGS  += -std=c11 $(WARN) -ffp-contract=off -fopenmp -D_POSIX_C_SOURCE=200809L -D_DEFAULT_SOURCE
CPPFLAGS += -Icommon $(HDF5_CFLAGS)
LDLIBS   += $(HDF5_LIBS) -lgsl -lgslcblas -lz -lm -fopenmp

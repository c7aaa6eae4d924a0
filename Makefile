# sf — tools for dense-suspension flow.
#   make            build bin/ (libsf + every tool)
#   make check      install missing build/test packages (as root), build, run all tests
#   make demo       install missing packages, build, run the default pipeline end to end
#   make bench      benchmarks (tests/bench/, results in tests/bench/RESULTS*.md)
#   make bench-scaling  cost against N, 1e3 to 1e5 (tests/bench/RESULTS-scaling.md)
#   make bench-preset   each preset's CPU, extrapolated from slices (tests/bench/RESULTS-preset-cost.md)
#   make bench-cholmod  CHOLMOD against sf's IC(0)-CG on dumped solves (tests/bench/RESULTS-cholmod.md;
#                   needs libsuitesparse-dev, installed by hand: CHOLMOD is no dependency of sf)
#   make validate   slow physics checks (tests/validate/)
#   make fuzz       coverage-guided fuzzing of the readers for FUZZ_SECONDS each (FUZZ_RUNS=N: N executions)
#   make man        regenerate man/sf-effects.7's catalogue from `sf-run --list-effects`
#   make install    PREFIX=/usr/local DESTDIR= : tools, man pages, and under
#                   PREFIX/share/sf scenes/, pipelines/ (make files, plots/), python/sfio.py
include config.mk

VERSION := 0.1.0
CPPFLAGS += -DSF_VERSION='"$(VERSION)"' -DSF_DATADIR='"$(PREFIX)/share/sf"'

LIB_SRC   := $(sort $(wildcard common/*.c common/effects/*.c common/flows/*.c common/integrators/*.c))
LIB_OBJ   := $(LIB_SRC:%.c=build/%.o)
TOOL_SRC  := $(sort $(wildcard tools/*.c))
TOOL_DIRS := $(sort $(patsubst %/,%,$(dir $(wildcard tools/*/*.c))))
TOOLS     := $(TOOL_SRC:tools/%.c=bin/%) $(TOOL_DIRS:tools/%=bin/%)
UNIT_SRC  := $(sort $(wildcard tests/unit/test_*.c))
UNIT_BIN  := $(UNIT_SRC:tests/unit/%.c=build/tests/%)
ASAN_BIN  := $(UNIT_SRC:tests/unit/%.c=build/asan/tests/%)
ASAN_OBJ  := $(LIB_SRC:%.c=build/asan/%.o)
ASAN_FLAGS := -fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined

.PHONY: all deps test-deps check unit asan regress demo bench bench-scaling bench-preset bench-cholmod validate fuzz install clean figures accuracy man
all: $(TOOLS)

deps:
	@sh .ci/deps build
test-deps:
	@sh .ci/deps test

build/%.o: %.c $(wildcard common/*.h common/effects/*.h common/flows/*.h common/integrators/*.h) config.mk
	@mkdir -p $(@D)
	$(CC) $(CPPFLAGS) $(CFLAGS) -c $< -o $@

build/libsf.a: $(LIB_OBJ)
	@rm -f $@
	ar rcs $@ $^

bin/%: tools/%.c build/libsf.a
	@mkdir -p bin
	$(CC) $(CPPFLAGS) $(CFLAGS) $< build/libsf.a $(LDLIBS) -o $@

.SECONDEXPANSION:
bin/%: $$(wildcard tools/%/*.c) $$(wildcard tools/%/*.h) build/libsf.a
	@mkdir -p bin
	$(CC) $(CPPFLAGS) -Itools/$* $(CFLAGS) $(filter %.c,$^) build/libsf.a $(LDLIBS) -o $@

build/tests/%: tests/unit/%.c tests/unit/check.h build/libsf.a
	@mkdir -p $(@D)
	$(CC) $(CPPFLAGS) -Itests/unit $(CFLAGS) $< build/libsf.a $(LDLIBS) -o $@

build/asan/%.o: %.c $(wildcard common/*.h common/effects/*.h common/flows/*.h common/integrators/*.h) config.mk
	@mkdir -p $(@D)
	$(CC) $(CPPFLAGS) $(CFLAGS) -O1 $(ASAN_FLAGS) -c $< -o $@

build/asan/libsf.a: $(ASAN_OBJ)
	@rm -f $@
	ar rcs $@ $^

build/asan/tests/%: tests/unit/%.c tests/unit/check.h build/asan/libsf.a
	@mkdir -p $(@D)
	$(CC) $(CPPFLAGS) -Itests/unit $(CFLAGS) -O1 $(ASAN_FLAGS) $< build/asan/libsf.a $(LDLIBS) -o $@

# The test suite: unit tests, the same under ASan/UBSan, then tool regression
# scripts. tests/run prints one line per test and the closing "N passed, N failed".
check: test-deps
	@$(MAKE) --no-print-directory all $(UNIT_BIN) $(ASAN_BIN)
	@sh tests/run

unit: $(UNIT_BIN)
	@SF_ONLY=unit sh tests/run
asan: $(ASAN_BIN)
	@SF_ONLY=asan sh tests/run
regress: all
	@SF_ONLY=regress sh tests/run

demo: deps
	@$(MAKE) --no-print-directory all
	@$(MAKE) --no-print-directory -f pipelines/demo.mk

figures: all
	@$(MAKE) --no-print-directory -f pipelines/paper.mk figures

accuracy: deps
	@$(MAKE) --no-print-directory all
	@$(MAKE) --no-print-directory -f pipelines/accuracy.mk

bench: deps
	@$(MAKE) --no-print-directory all
	@sh tests/bench/run
bench-scaling: deps
	@$(MAKE) --no-print-directory all
	@sh tests/bench/scaling.sh
bench-preset: deps
	@$(MAKE) --no-print-directory all
	@sh tests/bench/preset-cost.sh
bench-cholmod:
	@$(MAKE) --no-print-directory all
	@sh tests/bench/cholmod.sh

validate: test-deps
	@$(MAKE) --no-print-directory all
	@sh tests/validate/run

FUZZ_SECONDS ?= 60
fuzz: all
	@FUZZ_RUNS="$(FUZZ_RUNS)" FUZZ_TARGETS="$(FUZZ_TARGETS)" sh tests/fuzz/run $(FUZZ_SECONDS)

# The catalogue sections of man/sf-effects.7 (from .Sh GLOBAL KEYS up to .Sh
# SEE ALSO) are generated from the registry: after adding an effect or a flow,
# `make man` rewrites them (regress/sf-run/effects-man checks they agree).
man: bin/sf-run
	bin/sf-run --list-effects | python3 tests/regress/sf-run/effects-man.py > build/sf-effects.body
	awk 'FNR == NR { body = body $$0 "\n"; next } /^\.Sh GLOBAL KEYS/ { printf "%s", body; skip = 1 } \
	     /^\.Sh SEE ALSO/ { skip = 0 } !skip' build/sf-effects.body man/sf-effects.7 > build/sf-effects.7
	mv build/sf-effects.7 man/sf-effects.7

SHARE := $(DESTDIR)$(PREFIX)/share/sf
install: all
	install -d $(DESTDIR)$(PREFIX)/bin $(DESTDIR)$(PREFIX)/share/man/man1 $(DESTDIR)$(PREFIX)/share/man/man5 $(DESTDIR)$(PREFIX)/share/man/man7
	install -m 755 $(TOOLS) $(DESTDIR)$(PREFIX)/bin
	for m in man/*.1; do [ -f "$$m" ] && install -m 644 "$$m" $(DESTDIR)$(PREFIX)/share/man/man1; done; true
	for m in man/*.5; do [ -f "$$m" ] && install -m 644 "$$m" $(DESTDIR)$(PREFIX)/share/man/man5; done; true
	for m in man/*.7; do [ -f "$$m" ] && install -m 644 "$$m" $(DESTDIR)$(PREFIX)/share/man/man7; done; true
	install -d $(SHARE)/scenes $(SHARE)/pipelines/plots $(SHARE)/python
	install -m 644 pipelines/scenes/*.scene $(SHARE)/scenes
	install -m 644 pipelines/*.mk pipelines/*.md $(SHARE)/pipelines
	install -m 755 $(wildcard pipelines/*.py pipelines/*.sh) $(SHARE)/pipelines
	install -m 644 pipelines/plots/*.gp $(SHARE)/pipelines/plots
	install -d $(SHARE)/pipelines/states/val/L100-phi0.57 $(SHARE)/pipelines/results/production
	install -m 644 pipelines/states/val/L100-phi0.57/*.lammpstrj.gz $(SHARE)/pipelines/states/val/L100-phi0.57
	install -m 644 pipelines/results/production/law.txt pipelines/results/production/model-error.txt $(SHARE)/pipelines/results/production
	install -m 644 python/sfio.py $(SHARE)/python

clean:
	rm -rf build bin

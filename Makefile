# kiri - plain GNU Makefile. `make`, `make test`, `make check`, `make bench`,
# `make fuzz`, `make deps`, `make install PREFIX=...`, `make format`, `make clean`.

CC      ?= cc
BUILD   ?= build
PREFIX  ?= /usr/local
DEBUG   ?= 0
SAN     ?= 0
# OPENMP=0 builds without OpenMP: every #pragma omp is then ignored and
# every omp_* call sits under #ifdef _OPENMP (the serial branches).
OPENMP  ?= 1

PKG_CONFIG ?= pkg-config
NCURSES_PC := $(shell $(PKG_CONFIG) --exists ncursesw 2>/dev/null && echo ncursesw || echo ncurses)
PKGS       := yaml-0.1 libxml-2.0
PKG_CFLAGS := $(shell $(PKG_CONFIG) --cflags $(PKGS) 2>/dev/null)
PKG_LIBS   := $(shell $(PKG_CONFIG) --libs $(PKGS) 2>/dev/null)
# CHOLMOD ships no .pc file in Debian 12: headers in the suitesparse folder.
CHOLMOD_CFLAGS := -I/usr/include/suitesparse
CHOLMOD_LIBS   := -lcholmod -lsuitesparseconfig
CMOCKA_LIBS    := $(shell $(PKG_CONFIG) --libs cmocka 2>/dev/null || echo -lcmocka)

WARN    := -Wall -Wextra -Wshadow -Wstrict-prototypes -Wmissing-prototypes -Werror
ifeq ($(DEBUG),1)
OPT     := -O0 -g -DKIRI_DEBUG
else
OPT     ?= -O2
endif
ifeq ($(SAN),1)
OPT     := -O1 -g -DKIRI_DEBUG
SANFLAGS := -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer
endif

# Nothing reads errno after a math call or traps on floating-point
# exceptions; without these, GCC keeps a branch around every sqrt and
# refuses to vectorise loops with selects (the solver's local step).
# -std=c11 turns contraction off, so no FMA was ever emitted: on again.
FPFLAGS := -fno-math-errno -fno-trapping-math -ffp-contract=fast

ifeq ($(OPENMP),1)
OMPFLAGS := -fopenmp
else
OMPFLAGS := -Wno-unknown-pragmas
endif

CPPFLAGS += -D_POSIX_C_SOURCE=200809L -D_DEFAULT_SOURCE -Isrc -I. $(CHOLMOD_CFLAGS) $(PKG_CFLAGS)
CFLAGS   += -std=c11 $(WARN) $(OPT) $(FPFLAGS) $(SANFLAGS) -pthread $(OMPFLAGS) -MMD -MP
LDFLAGS  += $(SANFLAGS) -pthread $(filter -fopenmp,$(OMPFLAGS))
LDLIBS   += $(PKG_LIBS) $(CHOLMOD_LIBS) -llapack -lblas -lm

# The library is every .c under src/ but the command-line front end
# (src/cli/); the benchmark (bench/) links into the binary only.
CLI_SRC  := $(wildcard src/cli/*.c)
BENCH_SRC := bench/bench.c
# The terminal front end (tui/) links into the binary too, with curses.
TUI_SRC  := $(wildcard tui/*.c)
LIB_SRC  := $(filter-out $(CLI_SRC),$(shell find src -name '*.c' | LC_ALL=C sort))
LIB_OBJ  := $(LIB_SRC:%.c=$(BUILD)/obj/%.o)
CLI_OBJ  := $(CLI_SRC:%.c=$(BUILD)/obj/%.o) $(BENCH_SRC:%.c=$(BUILD)/obj/%.o) \
            $(TUI_SRC:%.c=$(BUILD)/obj/%.o)
NCURSES_CFLAGS := $(shell $(PKG_CONFIG) --cflags $(NCURSES_PC) 2>/dev/null)
NCURSES_LIBS   := $(shell $(PKG_CONFIG) --libs $(NCURSES_PC) 2>/dev/null || echo -lncursesw)
$(TUI_SRC:%.c=$(BUILD)/obj/%.o): CPPFLAGS += $(NCURSES_CFLAGS)
LIB      := $(BUILD)/libkiri.a
BIN      := $(BUILD)/kiri

# One cmocka binary per tests/test_<module>.c, linked with the shared fixtures.
TEST_SRC := $(wildcard tests/test_*.c)
TEST_BIN := $(TEST_SRC:tests/%.c=$(BUILD)/tests/%)
FIX_SRC  := $(wildcard tests/fixtures*.c)
FIX_OBJ  := $(FIX_SRC:tests/%.c=$(BUILD)/tests/%.o)

.PHONY: all test check layout bench fuzz deps install format clean
all: $(BIN)

$(LIB): $(LIB_OBJ)
	@mkdir -p $(@D)
	rm -f $@
	$(AR) rcs $@ $^

$(BIN): $(CLI_OBJ) $(LIB)
	$(CC) $(LDFLAGS) -o $@ $(CLI_OBJ) $(LIB) $(LDLIBS) $(NCURSES_LIBS)

$(BUILD)/obj/%.o: %.c
	@mkdir -p $(@D)
	$(CC) $(CPPFLAGS) $(CFLAGS) -c -o $@ $<

$(BUILD)/tests/%.o: tests/%.c
	@mkdir -p $(@D)
	$(CC) $(CPPFLAGS) -Itests $(CFLAGS) -c -o $@ $<

$(BUILD)/tests/test_%: $(BUILD)/tests/test_%.o $(FIX_OBJ) $(LIB)
	$(CC) $(LDFLAGS) -o $@ $< $(FIX_OBJ) $(LIB) $(LDLIBS) $(CMOCKA_LIBS)

# The include rule between the modules (tests/layout.sh says it), and no
# circle of calls between the solver's files (tests/calls.sh).
layout:
	@sh tests/layout.sh
	@sh tests/calls.sh src/solver

test: layout $(TEST_BIN) $(BIN)
	@KIRI=$(BIN) sh tests/run.sh $(TEST_BIN)

# The same tests under AddressSanitizer and UndefinedBehaviorSanitizer, built
# into their own directory so sanitized and plain objects never mix.
check:
	KIRI_TESTS=nomutation $(MAKE) BUILD=build/check SAN=1 test

# The same-run reference: ShapeOp 0.1's scheme restated with Eigen 3.4
# (bench/eigen_ref.cpp), built as the issue's figures were: -O3
# -march=native. Without Eigen (libeigen3-dev) and g++ the bench says so and
# compares with the issue's figures alone.
CXX        ?= c++
EIGEN_CFLAGS := $(shell $(PKG_CONFIG) --cflags-only-I eigen3 2>/dev/null | sed 's/-I/-isystem /g')
EIGEN_REF  := $(BUILD)/bench/eigen_ref
$(EIGEN_REF): bench/eigen_ref.cpp
	@mkdir -p $(@D)
	$(CXX) -std=c++14 -O3 -march=native -fopenmp $(EIGEN_CFLAGS) -Wall -Wextra -Werror -o $@ $<

bench: $(BIN) $(if $(EIGEN_CFLAGS),$(EIGEN_REF))
	sh bench/bench.sh $(BIN) $(if $(EIGEN_CFLAGS),$(EIGEN_REF))
	sh bench/examples.sh $(BIN)
	sh bench/live.sh $(BIN)

FUZZ_SECONDS ?= 60
FUZZ_SRC := $(wildcard tests/fuzz_*.c)
FUZZ_BIN := $(FUZZ_SRC:tests/%.c=build/fuzz/%)
build/fuzz/%: tests/%.c $(LIB_SRC)
	@mkdir -p $(@D)
	clang $(CPPFLAGS) -std=c11 -g -O1 -fsanitize=fuzzer,address,undefined -o $@ $< $(LIB_SRC) $(LDLIBS)
fuzz: $(FUZZ_BIN)
	sh tests/fuzz.sh $(FUZZ_SECONDS) $(FUZZ_BIN)

DEB_PKGS := libsuitesparse-dev liblapack-dev libblas-dev libopenblas0-pthread libyaml-dev libncurses-dev libxml2-dev libcmocka-dev pkg-config tmux vim
deps:
	@missing=""; for p in $(DEB_PKGS); do \
	  dpkg-query -W -f='$${Status}' $$p 2>/dev/null | grep -q "install ok installed" || missing="$$missing $$p"; \
	done; \
	if [ -n "$$missing" ]; then \
	  echo "installing:$$missing"; \
	  SUDO=""; [ "$$(id -u)" -ne 0 ] && SUDO=sudo; \
	  $$SUDO apt-get update && DEBIAN_FRONTEND=noninteractive $$SUDO apt-get install -y $$missing; \
	else echo "deps: all present"; fi

install: $(BIN)
	install -d $(DESTDIR)$(PREFIX)/bin
	install -m 755 $(BIN) $(DESTDIR)$(PREFIX)/bin/kiri

format:
	clang-format -i $$(find src bench -name "*.[ch]") tests/*.c $(wildcard tests/*.h tui/*.c tui/*.h)

clean:
	rm -rf build

-include $(shell find $(BUILD)/obj -name "*.d" 2>/dev/null) $(wildcard $(BUILD)/tests/*.d)

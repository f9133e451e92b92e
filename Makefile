# voxwarp - build with GNU make.
#
#   make                 build/libvoxwarp.a, build/voxwarp and, with OpenImageIO,
#                        the plugin build/voxwarp-oiio.so (src/oiio.cpp), which
#                        the library dlopen()s on first use of such a format
#   make test            build and run the cmocka test suite and tests/fresh-clone.sh
#   make SANITIZE=1 test the same under AddressSanitizer + UBSan (build-san/)
#   make THREADS=0       no pthreads: everything runs on the calling thread
#   make OIIO=0          never use OpenImageIO even if pkg-config finds it
#   make install PREFIX=/usr/local [DESTDIR=...]
#   make bench           scripts/bench.sh (not part of the tests)
#   make fuzz [FUZZ_SECONDS=300]  libFuzzer on every reader (clang)

PREFIX  ?= /usr/local
CC      ?= cc
CXX     ?= c++
OPT     ?= -O2
SANITIZE ?= 0
THREADS ?= 1
OIIO    ?= auto

ifeq ($(OIIO),auto)
  OIIO := $(shell pkg-config --exists OpenImageIO 2>/dev/null && echo 1 || echo 0)
endif

VARIANT :=
ifeq ($(SANITIZE),1)
  VARIANT := $(VARIANT)-san
endif
ifeq ($(THREADS),0)
  VARIANT := $(VARIANT)-nothreads
endif
ifeq ($(origin OIIO)$(OIIO),command line0)
  VARIANT := $(VARIANT)-nooiio
endif
BUILD ?= build$(VARIANT)

WARN     := -Wall -Wextra
# _FILE_OFFSET_BITS=64: 64-bit off_t and ino_t on 32-bit targets (armhf),
# else stat() and readdir() fail with EOVERFLOW on large inode numbers,
# 64-bit directory offsets or files over 2 GiB (src/fileio.c checks it)
CPPFLAGS += -Iinclude -Isrc -D_DEFAULT_SOURCE -D_FILE_OFFSET_BITS=64
CFLAGS   ?= -g
CFLAGS   += -std=c11 $(OPT) $(WARN)
CXXFLAGS ?= -g
CXXFLAGS += -std=c++17 $(OPT) $(WARN)
LDLIBS   := $(shell pkg-config --libs libpng zlib 2>/dev/null || echo -lpng -lz) -lm

ifeq ($(SANITIZE),1)
  SANFLAGS := -fsanitize=address,undefined,float-cast-overflow \
              -fno-sanitize-recover=undefined,float-cast-overflow -fno-omit-frame-pointer
  CFLAGS   += $(SANFLAGS)
  CXXFLAGS += $(SANFLAGS)
  LDFLAGS  += $(SANFLAGS)
endif
ifeq ($(THREADS),0)
  CPPFLAGS += -DVW_NO_THREADS
else
  CFLAGS   += -pthread
  LDLIBS   += -pthread
endif
# OpenImageIO is linked only into the plugin, never into the library or
# the programs (it would load ~260 shared libraries at every start); the
# library's loader (src/oiio_load.c) needs dlopen, in libc since glibc 2.34.
PLUGIN :=
ifeq ($(OIIO),1)
  CPPFLAGS += -DVW_HAVE_OIIO -DVW_PLUGIN_DIR='"$(PREFIX)/lib/voxwarp"'
  OIIO_CFLAGS := $(shell pkg-config --cflags OpenImageIO)
  OIIO_LIBS := $(shell pkg-config --libs OpenImageIO)
  LDLIBS   += $(shell printf '\043include <dlfcn.h>\nint main(void){return !dlopen(0,0);}' | \
                $(CC) -x c - -o /dev/null 2>/dev/null || echo -ldl)
  PLUGIN   := $(BUILD)/voxwarp-oiio.so
  # the install folder is compiled into oiio_load.o: rebuild it when
  # PREFIX changes (make install PREFIX=/opt after a plain make)
  PREFIX_STAMP := $(BUILD)/obj/prefix
  $(shell mkdir -p $(BUILD)/obj && { [ "`cat $(PREFIX_STAMP) 2>/dev/null`" = "$(PREFIX)" ] || \
      echo "$(PREFIX)" > $(PREFIX_STAMP); })
endif

LIB_SRC  := $(wildcard src/*.c)
LIB_OBJ  := $(LIB_SRC:src/%.c=$(BUILD)/obj/%.o)
CLI_SRC  := $(wildcard src/cli/*.c)
CLI_OBJ  := $(CLI_SRC:src/cli/%.c=$(BUILD)/obj/cli/%.o)
TEST_SRC := $(wildcard tests/test_*.c)
TEST_BIN := $(TEST_SRC:tests/%.c=$(BUILD)/tests/%)
TEST_LIB := $(BUILD)/obj/tests/testutil.o
HDRS     := include/voxwarp.h src/vw_internal.h $(wildcard src/*.h)

LIB := $(BUILD)/libvoxwarp.a
BIN := $(BUILD)/voxwarp
# examples/*.c: programs using only the public header (built by default)
EX_BIN := $(patsubst examples/%.c,$(BUILD)/examples/%,$(wildcard examples/*.c))

.PHONY: all test install clean bench fuzz examples
all: $(LIB) $(BIN) $(PLUGIN) $(EX_BIN)
examples: $(EX_BIN)

$(BUILD)/obj/%.o: src/%.c $(HDRS)
	@mkdir -p $(dir $@)
	$(CC) $(CPPFLAGS) $(CFLAGS) -c $< -o $@

# only vw_oiio_plugin_v1 is exported; -z defs: the plugin must not need
# any symbol of the program (it gets the core functions it calls from the
# loader), so it loads into any program linked with libvoxwarp.a
$(BUILD)/obj/plugin/oiio.o: src/oiio.cpp $(HDRS)
	@mkdir -p $(dir $@)
	$(CXX) $(CPPFLAGS) $(OIIO_CFLAGS) $(CXXFLAGS) -fPIC -fvisibility=hidden -c $< -o $@

$(BUILD)/obj/oiio_load.o: $(PREFIX_STAMP)

$(PLUGIN): $(BUILD)/obj/plugin/oiio.o
	$(CXX) -shared $(LDFLAGS) -Wl,-z,defs $< $(OIIO_LIBS) -o $@

$(BUILD)/obj/cli/%.o: src/cli/%.c src/cli/cli.h $(HDRS)
	@mkdir -p $(dir $@)
	$(CC) $(CPPFLAGS) $(CFLAGS) -c $< -o $@

$(LIB): $(LIB_OBJ)
	@rm -f $@
	$(AR) rcs $@ $^

$(BIN): $(CLI_OBJ) $(LIB)
	$(CC) $(LDFLAGS) $(CLI_OBJ) $(LIB) $(LDLIBS) -o $@

$(BUILD)/examples/%: examples/%.c include/voxwarp.h $(LIB)
	@mkdir -p $(dir $@)
	$(CC) -Iinclude $(CFLAGS) $(LDFLAGS) $< $(LIB) $(LDLIBS) -o $@

$(BUILD)/obj/tests/%.o: tests/%.c $(wildcard tests/*.h) $(HDRS)
	@mkdir -p $(dir $@)
	$(CC) $(CPPFLAGS) $(CFLAGS) -c $< -o $@

# these tests compile the CLI sources they test into themselves
$(BUILD)/obj/tests/test_stream.o $(BUILD)/obj/tests/test_cli_rotate.o: $(CLI_SRC) src/cli/cli.h

$(BUILD)/tests/%: $(BUILD)/obj/tests/%.o $(TEST_LIB) $(LIB)
	@mkdir -p $(dir $@)
	$(CC) $(LDFLAGS) $< $(TEST_LIB) $(LIB) -lcmocka $(LDLIBS) -o $@

# the test programs are in $(BUILD)/tests/, not next to the plugin
test: $(LIB) $(BIN) $(PLUGIN) $(EX_BIN) $(TEST_BIN)
	@VW_BIN=$(BUILD)/voxwarp VOXWARP_PLUGIN_DIR=$(BUILD) sh tests/run.sh $(TEST_BIN)
	@sh tests/fresh-clone.sh

install: $(LIB) $(BIN) $(PLUGIN)
	install -d $(DESTDIR)$(PREFIX)/include $(DESTDIR)$(PREFIX)/lib/pkgconfig \
	    $(DESTDIR)$(PREFIX)/bin $(DESTDIR)$(PREFIX)/share/man/man1
	install -m 644 include/voxwarp.h $(DESTDIR)$(PREFIX)/include/
	install -m 644 $(LIB) $(DESTDIR)$(PREFIX)/lib/
	install -m 755 $(BIN) $(DESTDIR)$(PREFIX)/bin/
	[ -z "$(PLUGIN)" ] || { install -d $(DESTDIR)$(PREFIX)/lib/voxwarp && \
	    install -m 755 $(PLUGIN) $(DESTDIR)$(PREFIX)/lib/voxwarp/; }
	[ ! -f doc/voxwarp.1 ] || install -m 644 doc/voxwarp.1 $(DESTDIR)$(PREFIX)/share/man/man1/
	sed -e 's|@PREFIX@|$(PREFIX)|' -e 's|@VERSION@|$(shell sed -n 's/.*VW_VERSION_STRING "\(.*\)"/\1/p' include/voxwarp.h)|' \
	    -e 's|@LIBS@|$(LDLIBS)|' voxwarp.pc.in > $(DESTDIR)$(PREFIX)/lib/pkgconfig/voxwarp.pc

FUZZ_SECONDS ?= 60
fuzz:
	bash scripts/fuzz.sh $(FUZZ_SECONDS)

bench: $(LIB) $(BIN)
	bash scripts/bench.sh

clean:
	rm -rf build build-*

.SECONDARY:

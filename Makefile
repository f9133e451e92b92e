# voxwarp - build with GNU make.
#
#   make                 build/libvoxwarp.a, build/libvoxwarp.so, build/voxwarp
#                        and, with OpenImageIO,
#                        the plugin build/voxwarp-oiio.so (src/oiio.cpp), which
#                        the library dlopen()s on first use of such a format
#   make test            build and run the cmocka test suite and tests/fresh-clone.sh
#   make SANITIZE=1 test the same under AddressSanitizer + UBSan (build-san/)
#   make TSAN=1 test     the same under ThreadSanitizer (build-tsan/)
#   make THREADS=0       no pthreads: everything runs on the calling thread
#   make OIIO=0          never use OpenImageIO even if pkg-config finds it
#   make DEFLATE=0       PNGs through libpng only, even if libdeflate is found
#   make install PREFIX=/usr/local [DESTDIR=...]   the header, libvoxwarp.a,
#                        libvoxwarp.so.VERSION (+ the .so.MAJOR and .so
#                        links; run ldconfig after installing into a system
#                        folder), the tool, the plugin, voxwarp.pc, the man
#                        page; make uninstall with the same variables
#                        removes them
#   make check-install   tests/install.sh: install into a temporary folder,
#                        build examples/*.c against the installed voxwarp.pc
#                        (shared and --static), run them, uninstall
#   make check-config    tests/config.sh: changed flags rebuild the objects
#   make bench           scripts/bench.sh (not part of the tests)
#   make fuzz [FUZZ_SECONDS=300]  libFuzzer on every reader and the render
#                        paths (clang)

PREFIX  ?= /usr/local
CC      ?= cc
CXX     ?= c++
OPT     ?= -O2
SANITIZE ?= 0
TSAN    ?= 0
THREADS ?= 1
OIIO    ?= auto
DEFLATE ?= auto

ifeq ($(OIIO),auto)
  OIIO := $(shell pkg-config --exists OpenImageIO 2>/dev/null && echo 1 || echo 0)
endif
ifeq ($(DEFLATE),auto)
  DEFLATE := $(shell pkg-config --exists libdeflate 2>/dev/null && echo 1 || echo 0)
endif

VARIANT :=
ifeq ($(SANITIZE),1)
  VARIANT := $(VARIANT)-san
endif
ifeq ($(TSAN),1)
  ifeq ($(SANITIZE),1)
    $(error TSAN=1 and SANITIZE=1 cannot be combined)
  endif
  VARIANT := $(VARIANT)-tsan
endif
ifeq ($(THREADS),0)
  VARIANT := $(VARIANT)-nothreads
endif
ifeq ($(origin OIIO)$(OIIO),command line0)
  VARIANT := $(VARIANT)-nooiio
endif
ifeq ($(origin DEFLATE)$(DEFLATE),command line0)
  VARIANT := $(VARIANT)-nodeflate
endif
# a bare `make` builds everything, whatever rule comes first below
.DEFAULT_GOAL := all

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
ifeq ($(DEFLATE),1)
  CPPFLAGS += -DVW_HAVE_LIBDEFLATE
  LDLIBS   += $(shell pkg-config --libs libdeflate)
endif

ifeq ($(SANITIZE),1)
  SANFLAGS := -fsanitize=address,undefined,float-cast-overflow \
              -fno-sanitize-recover=undefined,float-cast-overflow -fno-omit-frame-pointer
  CFLAGS   += $(SANFLAGS)
  CXXFLAGS += $(SANFLAGS)
  LDFLAGS  += $(SANFLAGS)
endif
ifeq ($(TSAN),1)
  TSANFLAGS := -fsanitize=thread -fno-omit-frame-pointer
  CFLAGS   += $(TSANFLAGS)
  CXXFLAGS += $(TSANFLAGS)
  LDFLAGS  += $(TSANFLAGS)
  TEST_ENV := TSAN_OPTIONS="suppressions=$(CURDIR)/tests/tsan.supp $(TSAN_OPTIONS)"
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
  CPPFLAGS += -DVW_HAVE_OIIO
  # the install folder is compiled into these objects only: they depend
  # on a stamp of their own, so that make install PREFIX=/opt after a
  # plain make rebuilds them and not the whole build
  PREFIX_STAMP := $(BUILD)/prefix
  PREFIX_OBJ := $(BUILD)/obj/oiio_load.o $(BUILD)/obj/pic/oiio_load.o \
                $(BUILD)/obj/tests/test_plugin.o
  $(PREFIX_OBJ): CPPFLAGS += -DVW_PLUGIN_DIR='"$(PREFIX)/lib/voxwarp"'
  OIIO_CFLAGS := $(shell pkg-config --cflags OpenImageIO)
  OIIO_LIBS := $(shell pkg-config --libs OpenImageIO)
  LDLIBS   += $(shell printf '\043include <dlfcn.h>\nint main(void){return !dlopen(0,0);}' | \
                $(CC) -x c - -o /dev/null 2>/dev/null || echo -ldl)
  PLUGIN   := $(BUILD)/voxwarp-oiio.so
endif

# Every object and program depends on $(CONFIG), which holds the flags
# they are built with and is rewritten only when those change (make CFLAGS=..,
# OPT=.., THREADS=.. into an existing build folder, OpenImageIO installed
# since the last build), so a build never mixes objects made with
# different flags.
CONFIG := $(BUILD)/config
CONFIG_TEXT := CC=$(CC) CXX=$(CXX) CPPFLAGS=$(CPPFLAGS) CFLAGS=$(CFLAGS) \
  CXXFLAGS=$(CXXFLAGS) LDFLAGS=$(LDFLAGS) LDLIBS=$(LDLIBS) \
  OIIO_CFLAGS=$(OIIO_CFLAGS) OIIO_LIBS=$(OIIO_LIBS)
ifneq ($(CONFIG_TEXT),$(file <$(CONFIG)))
  $(shell mkdir -p $(BUILD))
  $(file >$(CONFIG),$(CONFIG_TEXT))
endif
ifneq ($(PREFIX_STAMP),)
  ifneq ($(PREFIX),$(file <$(PREFIX_STAMP)))
    $(shell mkdir -p $(BUILD))
    $(file >$(PREFIX_STAMP),$(PREFIX))
  endif
endif

LIB_SRC  := $(wildcard src/*.c)
LIB_OBJ  := $(LIB_SRC:src/%.c=$(BUILD)/obj/%.o)
# the shared library's objects: position-independent, kept apart so that
# the static library and the programs keep their non-PIC code
PIC_OBJ  := $(LIB_SRC:src/%.c=$(BUILD)/obj/pic/%.o)
CLI_SRC  := $(wildcard src/cli/*.c)
CLI_OBJ  := $(CLI_SRC:src/cli/%.c=$(BUILD)/obj/cli/%.o)
TEST_SRC := $(wildcard tests/test_*.c)
TEST_BIN := $(TEST_SRC:tests/%.c=$(BUILD)/tests/%)
TEST_LIB := $(BUILD)/obj/tests/testutil.o
HDRS     := include/voxwarp.h src/vw_internal.h $(wildcard src/*.h)

# the compositor's AVX2 kernels (src/composite_avx2.c) and the
# perspective compositor's AVX2 build (src/composite_persp_avx2.c):
# objects of their own built with -mavx2 (no FMA, no contraction: the
# same bits as the SSE2 baseline), used only when the CPU has AVX2;
# elsewhere the files compile to stubs and the baseline runs.  override:
# also when CFLAGS is given on the command line (make CFLAGS=...)
ifneq ($(filter x86_64-% i386-% i486-% i586-% i686-%,$(shell $(CC) -dumpmachine)),)
  SIMD_OBJ := $(BUILD)/obj/composite_avx2.o $(BUILD)/obj/pic/composite_avx2.o \
              $(BUILD)/obj/composite_persp_avx2.o $(BUILD)/obj/pic/composite_persp_avx2.o
  $(SIMD_OBJ): override CFLAGS += -mavx2 -ffp-contract=off
endif
# the compositors built again with -mavx2 include their sources
$(BUILD)/obj/composite_avx2.o $(BUILD)/obj/pic/composite_avx2.o: src/composite.c
$(BUILD)/obj/composite_persp_avx2.o $(BUILD)/obj/pic/composite_persp_avx2.o: src/composite_persp.c

LIB := $(BUILD)/libvoxwarp.a
VERSION := $(shell sed -n 's/.*VW_VERSION_STRING "\(.*\)"/\1/p' include/voxwarp.h)
MAJOR   := $(firstword $(subst ., ,$(VERSION)))
SONAME  := libvoxwarp.so.$(MAJOR)
SOLIB   := $(BUILD)/libvoxwarp.so.$(VERSION)
# only the public API (vw_ and a letter) is exported from the shared
# library; the vw__ internals shared between the sources stay local
SOMAP   := $(BUILD)/libvoxwarp.map
BIN := $(BUILD)/voxwarp
# examples/*.c: programs using only the public header (built by default)
EX_BIN := $(patsubst examples/%.c,$(BUILD)/examples/%,$(wildcard examples/*.c))

.PHONY: all test install uninstall check-install check-config clean bench fuzz examples
all: $(LIB) $(SOLIB) $(BIN) $(PLUGIN) $(EX_BIN)
examples: $(EX_BIN)

$(BUILD)/obj/%.o: src/%.c $(HDRS) $(CONFIG)
	@mkdir -p $(dir $@)
	$(CC) $(CPPFLAGS) $(CFLAGS) -c $< -o $@

ifneq ($(PREFIX_OBJ),)
$(PREFIX_OBJ): $(PREFIX_STAMP)
endif

$(BUILD)/obj/pic/%.o: src/%.c $(HDRS) $(CONFIG)
	@mkdir -p $(dir $@)
	$(CC) $(CPPFLAGS) $(CFLAGS) -fPIC -c $< -o $@

$(SOMAP): $(CONFIG)
	printf '{\n  global: vw_[a-z]*;\n  local: *;\n};\n' > $@

# -z defs: the library names every library it needs, so that a program
# links with -lvoxwarp alone (pkg-config --libs); the unversioned name
# is for the linker, the soname for the loader
$(SOLIB): $(PIC_OBJ) $(SOMAP)
	$(CC) -shared $(LDFLAGS) -Wl,-soname,$(SONAME) -Wl,--version-script,$(SOMAP) \
	    -Wl,-z,defs $(PIC_OBJ) $(LDLIBS) -o $@
	ln -sf $(notdir $@) $(BUILD)/$(SONAME)
	ln -sf $(SONAME) $(BUILD)/libvoxwarp.so

# only vw_oiio_plugin_v1 is exported; -z defs: the plugin must not need
# any symbol of the program (it gets the core functions it calls from the
# loader), so it loads into any program linked with libvoxwarp.a
$(BUILD)/obj/plugin/oiio.o: src/oiio.cpp $(HDRS) $(CONFIG)
	@mkdir -p $(dir $@)
	$(CXX) $(CPPFLAGS) $(OIIO_CFLAGS) $(CXXFLAGS) -fPIC -fvisibility=hidden -c $< -o $@

$(PLUGIN): $(BUILD)/obj/plugin/oiio.o $(CONFIG)
	$(CXX) -shared $(LDFLAGS) -Wl,-z,defs $< $(OIIO_LIBS) -o $@

$(BUILD)/obj/cli/%.o: src/cli/%.c src/cli/cli.h $(HDRS) $(CONFIG)
	@mkdir -p $(dir $@)
	$(CC) $(CPPFLAGS) $(CFLAGS) -c $< -o $@

$(LIB): $(LIB_OBJ)
	@rm -f $@
	$(AR) rcs $@ $^

$(BIN): $(CLI_OBJ) $(LIB) $(CONFIG)
	$(CC) $(LDFLAGS) $(CLI_OBJ) $(LIB) $(LDLIBS) -o $@

$(BUILD)/examples/%: examples/%.c include/voxwarp.h $(LIB) $(CONFIG)
	@mkdir -p $(dir $@)
	$(CC) -Iinclude $(CFLAGS) $(LDFLAGS) $< $(LIB) $(LDLIBS) -o $@

$(BUILD)/obj/tests/%.o: tests/%.c $(wildcard tests/*.h) $(HDRS) $(CONFIG)
	@mkdir -p $(dir $@)
	$(CC) $(CPPFLAGS) $(CFLAGS) -c $< -o $@

# the fuzz regression test compiles the render fuzzer's harness into itself
$(BUILD)/obj/tests/test_fuzz_regress.o: tests/fuzz/fuzz_render.c

# these tests compile the CLI sources they test into themselves
$(BUILD)/obj/tests/test_stream.o $(BUILD)/obj/tests/test_cli_rotate.o: $(CLI_SRC) src/cli/cli.h

$(BUILD)/tests/%: $(BUILD)/obj/tests/%.o $(TEST_LIB) $(LIB) $(CONFIG)
	@mkdir -p $(dir $@)
	$(CC) $(LDFLAGS) $< $(TEST_LIB) $(LIB) -lcmocka $(LDLIBS) -o $@

# the test programs are in $(BUILD)/tests/, not next to the plugin
test: $(LIB) $(BIN) $(PLUGIN) $(EX_BIN) $(TEST_BIN)
	@$(TEST_ENV) VW_BIN=$(BUILD)/voxwarp VOXWARP_PLUGIN_DIR=$(BUILD) sh tests/run.sh $(TEST_BIN)
	@sh tests/fresh-clone.sh

LIBDIR := $(DESTDIR)$(PREFIX)/lib
install: $(LIB) $(SOLIB) $(BIN) $(PLUGIN)
	install -d $(DESTDIR)$(PREFIX)/include $(LIBDIR)/pkgconfig \
	    $(DESTDIR)$(PREFIX)/bin $(DESTDIR)$(PREFIX)/share/man/man1
	install -m 644 include/voxwarp.h $(DESTDIR)$(PREFIX)/include/
	install -m 644 $(LIB) $(LIBDIR)/
	install -m 755 $(SOLIB) $(LIBDIR)/
	ln -sf $(notdir $(SOLIB)) $(LIBDIR)/$(SONAME)
	ln -sf $(SONAME) $(LIBDIR)/libvoxwarp.so
	install -m 755 $(BIN) $(DESTDIR)$(PREFIX)/bin/
	[ -z "$(PLUGIN)" ] || { install -d $(LIBDIR)/voxwarp && \
	    install -m 755 $(PLUGIN) $(LIBDIR)/voxwarp/; }
	[ ! -f doc/voxwarp.1 ] || install -m 644 doc/voxwarp.1 $(DESTDIR)$(PREFIX)/share/man/man1/
	sed -e 's|@PREFIX@|$(PREFIX)|' -e 's|@VERSION@|$(VERSION)|' \
	    -e 's|@LIBS@|$(LDLIBS)|' voxwarp.pc.in > $(LIBDIR)/pkgconfig/voxwarp.pc

# removes what install puts there (whatever the build options were: the
# plugin and the man page too), then the folders it made if now empty
uninstall:
	rm -f $(DESTDIR)$(PREFIX)/include/voxwarp.h $(LIBDIR)/libvoxwarp.a \
	    $(LIBDIR)/libvoxwarp.so $(LIBDIR)/$(SONAME) $(LIBDIR)/$(notdir $(SOLIB)) \
	    $(DESTDIR)$(PREFIX)/bin/voxwarp $(LIBDIR)/voxwarp/voxwarp-oiio.so \
	    $(DESTDIR)$(PREFIX)/share/man/man1/voxwarp.1 $(LIBDIR)/pkgconfig/voxwarp.pc
	rmdir $(LIBDIR)/voxwarp $(LIBDIR)/pkgconfig 2>/dev/null || true

check-install: $(LIB) $(SOLIB) $(BIN) $(PLUGIN)
	sh tests/install.sh "$(MAKE)" "$(PREFIX)"

# tests/config.sh: changed flags rebuild the objects (a temporary folder)
check-config:
	sh tests/config.sh "$(MAKE)"

FUZZ_SECONDS ?= 60
fuzz:
	bash scripts/fuzz.sh $(FUZZ_SECONDS)

bench: $(LIB) $(BIN)
	bash scripts/bench.sh

clean:
	rm -rf build build-*

.SECONDARY:

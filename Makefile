# ldir: headless batch renderer for adaptively sampled Layered Depth Images.
# `make` builds build/ldir; `make test` builds, runs unit tests under ASan+UBSan and the CLI tests;
# `make demo` renders the default scene into out/demo/. All three install missing Debian packages first.

BUILD ?= build
SAN   ?= 0
CC    ?= gcc
CXX   ?= g++
ifeq ($(origin CC),default)
CC := gcc
endif
ifeq ($(origin CXX),default)
CXX := g++
endif

# OpenImageIO and OSMesa are linked only into their plugins (src/image/img_load.c,
# src/capture/gl_load.c) and the test programs.
PKGS_BASE := OpenEXR assimp libcjson zlib
PKGS := $(PKGS_BASE) OpenImageIO osmesa

WARN := -Wall -Wextra -Werror -Wshadow -Wstrict-prototypes -Wmissing-prototypes -Wvla -Wformat=2
# No -ffast-math anywhere: pixels are compared against goldens and NaN must stay NaN.
OPT  := -O2 -g
SANFLAGS :=
ifeq ($(SAN),1)
OPT      := -O1 -g -fno-omit-frame-pointer
SANFLAGS := -fsanitize=address,undefined -fno-sanitize-recover=all
endif

-include $(BUILD)/deps.mk

CFLAGS   = -std=c11 -D_XOPEN_SOURCE=700 -D_DEFAULT_SOURCE $(OPT) $(WARN) $(SANFLAGS) -Isrc $(PKG_CFLAGS) -MMD -MP
CXXFLAGS = -std=c++17 $(OPT) -Wall -Wextra -Werror $(SANFLAGS) -Isrc $(PKG_CFLAGS) -MMD -MP
LDLIBS   = $(PKG_LIBS) -lstdc++ -lm -lpthread

# The GL code (OSMesa): the executable loads it as a plugin (gl_load.c); the tests link it.
GL_C    := src/capture/glctx.c src/capture/raster.c src/render/meshmode.c
GL_OBJ  := $(GL_C:%.c=$(BUILD)/obj/%.o)
GL_PLUGIN := $(BUILD)/ldir-gl.so
EXE_C   := src/cli/main.c src/image/img_load.c src/capture/gl_load.c
EXE_OBJ := $(EXE_C:%.c=$(BUILD)/obj/%.o)
LIB_C   := $(filter-out $(EXE_C) $(GL_C),$(shell find src -name '*.c' | sort))
LIB_OBJ := $(LIB_C:%.c=$(BUILD)/obj/%.o)
LIB     := $(BUILD)/libldir.a
BIN     := $(BUILD)/ldir
# The image library (image.h): the executable loads it as a plugin (img_load.c); the tests link it.
IMG_OBJ := $(BUILD)/obj/src/image/oiio.o
PLUGIN  := $(BUILD)/ldir-oiio.so

TEST_SRC := $(sort $(wildcard tests/unit/test_*.c))
TEST_BIN := $(TEST_SRC:tests/unit/%.c=$(BUILD)/tests/%)
# Helpers the unit tests share (tests/unit/helpers_*.h): one archive linked into every test.
TEST_HELP_OBJ := $(patsubst %.c,$(BUILD)/obj/%.o,$(sort $(wildcard tests/unit/helpers_*.c)))
TEST_HELP := $(BUILD)/libtesthelp.a

.PHONY: all deps test unit demo clean golden fuzz behaviour corpus blender-fixture
all: $(BIN)

deps:
	@sh scripts/install-deps.sh

# Regenerated when missing (a fresh clone): installs packages, then records their flags.
$(BUILD)/deps.mk: scripts/install-deps.sh Makefile
	@mkdir -p $(BUILD)
	@sh scripts/install-deps.sh
	@printf 'PKG_CFLAGS := %s\nPKG_LIBS := %s\nOIIO_LIBS := %s\nGL_LIBS := %s\nCMOCKA_LIBS := %s\n' \
	  "$$(pkg-config --cflags $(PKGS))" "$$(pkg-config --libs $(PKGS_BASE))" \
	  "$$(pkg-config --libs OpenImageIO)" "$$(pkg-config --libs osmesa)" "$$(pkg-config --libs cmocka)" > $@

$(BUILD)/obj/%.o: %.c $(BUILD)/deps.mk
	@mkdir -p $(dir $@)
	$(CC) $(CFLAGS) -c $< -o $@

$(BUILD)/obj/%.o: %.cpp $(BUILD)/deps.mk
	@mkdir -p $(dir $@)
	$(CXX) $(CXXFLAGS) -c $< -o $@

$(BUILD)/obj/%.pic.o: %.c $(BUILD)/deps.mk
	@mkdir -p $(dir $@)
	$(CC) $(CFLAGS) -fPIC -c $< -o $@

$(BUILD)/obj/%.pic.o: %.cpp $(BUILD)/deps.mk
	@mkdir -p $(dir $@)
	$(CXX) $(CXXFLAGS) -fPIC -c $< -o $@

$(LIB): $(LIB_OBJ)
	@rm -f $@
	ar rcs $@ $^

# The whole library and its symbols exported: the plugins call back into it (core/plugin.h).
$(BIN): $(EXE_OBJ) $(LIB) $(PLUGIN) $(GL_PLUGIN)
	$(CXX) $(SANFLAGS) -rdynamic -o $@ $(EXE_OBJ) -Wl,--whole-archive $(LIB) -Wl,--no-whole-archive $(LDLIBS) -ldl

$(PLUGIN): $(BUILD)/obj/src/image/oiio.pic.o
	$(CXX) $(SANFLAGS) -shared -Wl,-Bsymbolic-functions -o $@ $< $(OIIO_LIBS)

$(GL_PLUGIN): $(GL_C:%.c=$(BUILD)/obj/%.pic.o)
	$(CC) $(SANFLAGS) -shared -Wl,-Bsymbolic-functions -o $@ $^ $(GL_LIBS)

$(TEST_HELP): $(TEST_HELP_OBJ)
	@rm -f $@
	ar rcs $@ $^

$(BUILD)/tests/%: tests/unit/%.c $(TEST_HELP) $(LIB) $(IMG_OBJ) $(GL_OBJ) $(BUILD)/deps.mk
	@mkdir -p $(dir $@)
	$(CC) $(CFLAGS) -Itests -o $@ $< $(TEST_HELP) $(IMG_OBJ) $(GL_OBJ) $(LIB) $(CMOCKA_LIBS) $(LDLIBS) $(OIIO_LIBS) $(GL_LIBS) -lstdc++

# Objects the tests link directly: kept, not removed as intermediates.
.SECONDARY: $(GL_OBJ) $(IMG_OBJ)

unit: $(TEST_BIN)

# Unit tests run under AddressSanitizer + UndefinedBehaviorSanitizer (build/asan);
# CLI tests run the optimised binary (build/ldir), which also makes the goldens' pixels.
test: deps
	@$(MAKE) --no-print-directory BUILD=build/asan SAN=1 unit build/asan/ldir
	@$(MAKE) --no-print-directory $(BIN)
	@sh tests/run.sh build/asan build

demo: deps $(BIN)
	@sh scripts/demo.sh $(BIN)

# libFuzzer harnesses of every reader (tests/fuzz/), FUZZ_SECONDS each; crashes go to tests/fuzz/regress/.
FUZZ_SECONDS ?= 30
fuzz: deps
	@sh scripts/fuzz.sh $(FUZZ_SECONDS)

# The scene corpus in every mode (docs/corpus.md): out/corpus/report.md and a contact sheet per scene.
corpus: deps $(BIN)
	@sh scripts/corpus.sh $(BIN) out/corpus

# Regenerate the golden frames on purpose (say why in the commit); prints what changed.
golden: deps $(BIN)
	@sh scripts/make-golden.sh $(BIN)

# Issue 5's behavioural targets on the golden set (adaptive holes, sparse >= 5x adaptive holes,
# splat fewer holes than sparse, adaptive PSNR >= dense - 0.5 dB on both scenes, wrong surface
# < 1 %) with the golden regression: what make test runs too, without the rest of the suite.
behaviour: deps
	@$(MAKE) --no-print-directory BUILD=build/asan SAN=1 unit build/asan/ldir
	@$(MAKE) --no-print-directory $(BIN)
	@LDIR=$(CURDIR)/$(BIN) LDIR_ASAN=$(CURDIR)/build/asan/ldir ROOT=$(CURDIR) sh tests/cli/golden.sh

# Remake tests/fixtures/blender with Blender (Debian's blender 3.4, not a dependency of make test;
# apt-get install blender first). Say why in the commit: tests/cli/blender.sh's floors follow it.
# The walk (scripts/blender_walk.path, ldir's coordinates) reaches Blender through ldir itself:
# the turntable imported, the walk written in its source's world (ldir path --dataset).
blender-fixture: $(BIN)
	rm -rf tests/fixtures/blender
	blender -b --factory-startup --python scripts/blender_turntable.py -- tests/fixtures/blender
	mkdir -p tests/fixtures/blender/walk
	cp scripts/blender_walk.path tests/fixtures/blender/walk/walk.path
	t=$$(mktemp -d) && $(BIN) --quiet import tests/fixtures/blender/turntable -o $$t/ds && \
	  $(BIN) --quiet path tests/fixtures/blender/walk/walk.path --to transforms --dataset $$t/ds -o $$t/p && \
	  blender -b --factory-startup --python scripts/blender_turntable.py -- $$t/out --path $$t/p/transforms.json && \
	  mv $$t/out/path/truth tests/fixtures/blender/walk/truth && rm -rf $$t

clean:
	rm -rf build build-fuzz

-include $(shell find $(BUILD)/obj -name '*.d' 2>/dev/null)
-include $(TEST_BIN:%=%.d)

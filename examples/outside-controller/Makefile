# An outside program built against an installed lugred with pkg-config:
#   PKG_CONFIG_PATH=/where/lugred/is/installed/lib/pkgconfig make
# The binary records the library's folder (-Wl,-rpath), so it finds liblugre-client.so.0 in a
# prefix the dynamic linker does not search ($HOME/.local, /opt/...) without LD_LIBRARY_PATH.
PKG_CONFIG ?= pkg-config
CFLAGS ?= -O2 -Wall -Wextra
override CFLAGS += $(shell $(PKG_CONFIG) --cflags lugre-client)
override LDFLAGS += -Wl,-rpath,$(shell $(PKG_CONFIG) --variable=libdir lugre-client)
override LDLIBS += $(shell $(PKG_CONFIG) --libs lugre-client) -lm

controller: controller.c
	$(CC) $(CFLAGS) -o $@ $< $(LDFLAGS) $(LDLIBS)

clean:
	rm -f controller
.PHONY: clean

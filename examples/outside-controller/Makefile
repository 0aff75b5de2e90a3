# An outside program built against an installed lugred with pkg-config:
#   PKG_CONFIG_PATH=/where/lugred/is/installed/lib/pkgconfig make
PKG_CONFIG ?= pkg-config
CFLAGS ?= -O2 -Wall -Wextra
override CFLAGS += $(shell $(PKG_CONFIG) --cflags lugre-client)
override LDLIBS += $(shell $(PKG_CONFIG) --libs lugre-client) -lm

controller: controller.c
	$(CC) $(CFLAGS) -o $@ $< $(LDFLAGS) $(LDLIBS)

clean:
	rm -f controller
.PHONY: clean

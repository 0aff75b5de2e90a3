/* wire.h: the lugre.v1 wire in C, defined once for the daemon and the client library: the
 * protocol version (from the .proto's Protocol enum) and the one map between the core's
 * error codes (lugre/error.h) and the wire's ErrorCode, both ways.
 *
 * Both directions read the same table (wire_errors.c), so they cannot disagree: every core
 * code has one wire code, and each wire code but OK comes back as the core code listed first
 * for it. tests/test_wire.c checks every value of both enums. */
#ifndef LUGRI_WIRE_H
#define LUGRI_WIRE_H

#include <stdint.h>

#include "lugre/v1/lugre.pb-c.h"

#define LUGRI_WIRE_MAJOR ((uint32_t)LUGRE__V1__PROTOCOL__PROTOCOL_MAJOR)
#define LUGRI_WIRE_MINOR ((uint32_t)LUGRE__V1__PROTOCOL__PROTOCOL_MINOR)

/* The wire code of a core code (lugre_err); INTERNAL for one the map does not know. */
Lugre__V1__ErrorCode lugri_wire_code_from_err(int err);
/* The core code of a wire code; LUGRE_EPROTO for a code this build does not know (a newer
 * daemon's). */
int lugri_wire_err_from_code(int code);

#endif

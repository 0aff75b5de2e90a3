/* test_wire.c: proto/wire, the lugre.v1 wire defined once: the version comes from the .proto,
 * and the error map is one table both ways, checked for every value of both enums. */
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>

#include <cmocka.h>

#include "lugre/error.h"
#include "wire.h"

static void test_version_from_the_proto(void **state)
{
    (void)state;
    const ProtobufCEnumValue *major = protobuf_c_enum_descriptor_get_value_by_name(
        &lugre__v1__protocol__descriptor, "PROTOCOL_MAJOR");
    assert_non_null(major);
    assert_int_equal(LUGRI_WIRE_MAJOR, (uint32_t)major->value);
    assert_int_equal(LUGRI_WIRE_MAJOR, 1);
}

/* Every wire code comes back as a core code that maps to the same wire code. */
static void test_every_wire_code_round_trips(void **state)
{
    (void)state;
    const ProtobufCEnumDescriptor *d = &lugre__v1__error_code__descriptor;
    assert_true(d->n_values >= 10);
    for (unsigned i = 0; i < d->n_values; i++) {
        int code = d->values[i].value;
        int err = lugri_wire_err_from_code(code);
        assert_true(code == LUGRE__V1__ERROR_CODE__OK ? err == LUGRE_OK : err < 0);
        assert_int_equal(lugri_wire_code_from_err(err), code);
    }
    assert_int_equal(lugri_wire_err_from_code(1000), LUGRE_EPROTO); /* a newer daemon's */
}

/* Every core code has a wire code; the client-side ones (no answer, local I/O) and unknown
 * codes are INTERNAL if a daemon ever sent them. */
static void test_every_core_code_has_a_wire_code(void **state)
{
    (void)state;
    for (int err = LUGRE_OK; err >= LUGRE_EINTERNAL; err--) {
        Lugre__V1__ErrorCode code = lugri_wire_code_from_err(err);
        if (err == LUGRE_ETIMEOUT || err == LUGRE_EIO)
            assert_int_equal(code, LUGRE__V1__ERROR_CODE__INTERNAL);
        else
            assert_int_equal(lugri_wire_code_from_err(lugri_wire_err_from_code((int)code)), code);
    }
    assert_int_equal(lugri_wire_code_from_err(-999), LUGRE__V1__ERROR_CODE__INTERNAL);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_version_from_the_proto),
        cmocka_unit_test(test_every_wire_code_round_trips),
        cmocka_unit_test(test_every_core_code_has_a_wire_code),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}

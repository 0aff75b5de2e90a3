/* replies.h: cmocka checks on a lugre.v1 Reply, for the tests that read replies themselves
 * (include after <cmocka.h>): its error code, ok, or a given error with no body. */
#ifndef LUGRI_TEST_SUPPORT_REPLIES_H
#define LUGRI_TEST_SUPPORT_REPLIES_H

#include "lugre/v1/lugre.pb-c.h"

/* The reply's error code; 0 when it has none (ok). */
static inline int reply_code(const Lugre__V1__Reply *r)
{
    return r->error ? (int)r->error->code : 0;
}

#define assert_ok(r)                                                                               \
    do {                                                                                           \
        if (reply_code(r))                                                                         \
            print_error("error %d: %s [%s]\n", reply_code(r), (r)->error->message,                 \
                        (r)->error->field);                                                        \
        assert_int_equal(reply_code(r), 0);                                                        \
    } while (0)
/* Error c, no body, and the error's field fld when fld is not NULL. */
#define assert_error(r, c, fld)                                                                    \
    do {                                                                                           \
        if (reply_code(r) != (c))                                                                  \
            print_error("got %d (%s), want %d\n", reply_code(r),                                   \
                        (r)->error ? (r)->error->message : "ok", (c));                             \
        assert_int_equal(reply_code(r), (c));                                                      \
        assert_int_equal((r)->body_case, LUGRE__V1__REPLY__BODY__NOT_SET);                         \
        if (fld)                                                                                   \
            assert_string_equal((r)->error->field, (const char *)(fld));                           \
    } while (0)

#endif

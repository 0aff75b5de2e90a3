/* wire_errors.c: the one table between lugre_err and lugre.v1's ErrorCode, and the Error
 * message to and from lugre_client_error (wire.h). */
#include <stddef.h>
#include <stdio.h>
#include <string.h>

#include "lugre/error.h"
#include "wire.h"

/* Core code -> wire code. Where several core codes share a wire code, the first row of that
 * wire code is what a client reads back. */
static const struct {
    int err;
    Lugre__V1__ErrorCode code;
} s_map[] = {
    {LUGRE_OK, LUGRE__V1__ERROR_CODE__OK},
    {LUGRE_EINVAL, LUGRE__V1__ERROR_CODE__INVALID_ARGUMENT},
    {LUGRE_EPROTO, LUGRE__V1__ERROR_CODE__INVALID_ARGUMENT},
    {LUGRE_ENOTFOUND, LUGRE__V1__ERROR_CODE__NOT_FOUND},
    {LUGRE_ESTATE, LUGRE__V1__ERROR_CODE__FAILED_PRECONDITION},
    {LUGRE_ELIMIT, LUGRE__V1__ERROR_CODE__RESOURCE_EXHAUSTED},
    {LUGRE_ENOMEM, LUGRE__V1__ERROR_CODE__RESOURCE_EXHAUSTED},
    {LUGRE_EPERM, LUGRE__V1__ERROR_CODE__PERMISSION_DENIED},
    {LUGRE_EAUTH, LUGRE__V1__ERROR_CODE__UNAUTHENTICATED},
    {LUGRE_ESOLVER, LUGRE__V1__ERROR_CODE__SOLVER_FAILED},
    {LUGRE_EUNSTABLE, LUGRE__V1__ERROR_CODE__SOLVER_FAILED},
    {LUGRE_EUNIMPL, LUGRE__V1__ERROR_CODE__UNIMPLEMENTED},
    {LUGRE_EINTERNAL, LUGRE__V1__ERROR_CODE__INTERNAL},
};

Lugre__V1__ErrorCode lugri_wire_code_from_err(int err)
{
    for (size_t i = 0; i < sizeof s_map / sizeof s_map[0]; i++)
        if (s_map[i].err == err)
            return s_map[i].code;
    return LUGRE__V1__ERROR_CODE__INTERNAL;
}

int lugri_wire_err_from_code(int code)
{
    for (size_t i = 0; i < sizeof s_map / sizeof s_map[0]; i++)
        if ((int)s_map[i].code == code)
            return s_map[i].err;
    return LUGRE_EPROTO;
}

/* ---- the Error message ------------------------------------------------------------------ */

void lugri_wire_error_to_msg(const lugre_client_error *e, Lugre__V1__Error *m)
{
    lugre__v1__error__init(m);
    m->code = lugri_wire_code_from_err(e->code);
    m->message = (char *)e->message;
    m->field = (char *)e->field;
    m->current_step = e->current_step;
}

int lugri_wire_error_from_msg(const Lugre__V1__Error *m, lugre_client_error *e)
{
    memset(e, 0, sizeof *e);
    e->code = lugri_wire_err_from_code((int)m->code);
    e->wire_code = (int)m->code;
    e->current_step = m->current_step;
    snprintf(e->message, sizeof e->message, "%s",
             m->message && m->message[0] ? m->message : lugre_strerror(e->code));
    snprintf(e->field, sizeof e->field, "%s", m->field ? m->field : "");
    return e->code;
}

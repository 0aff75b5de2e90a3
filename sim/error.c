/* error.c: names of the lugre_err codes. */
#include "lugre/error.h"

const char *lugre_strerror(int code)
{
    switch (code) {
    case LUGRE_OK:
        return "ok";
    case LUGRE_EINVAL:
        return "invalid argument";
    case LUGRE_ENOMEM:
        return "out of memory";
    case LUGRE_ESOLVER:
        return "solver failed";
    case LUGRE_EUNSTABLE:
        return "step past the method's stability limit";
    case LUGRE_ENOTFOUND:
        return "not found";
    case LUGRE_ESTATE:
        return "failed precondition";
    case LUGRE_ELIMIT:
        return "limit reached";
    case LUGRE_EPERM:
        return "permission denied";
    case LUGRE_EAUTH:
        return "unauthenticated";
    case LUGRE_EPROTO:
        return "protocol error";
    case LUGRE_ETIMEOUT:
        return "timed out";
    case LUGRE_EIO:
        return "input/output error";
    case LUGRE_EUNIMPL:
        return "not implemented";
    case LUGRE_EINTERNAL:
        return "internal error";
    default:
        return "unknown error";
    }
}

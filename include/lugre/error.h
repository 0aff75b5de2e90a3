/* lugre/error.h: the one error enum of lugred, shared by the core, the server and the client.
 * 0 is success, every error is negative; lugre_strerror() names each one. */
#ifndef LUGRE_ERROR_H
#define LUGRE_ERROR_H

#ifdef __cplusplus
extern "C" {
#endif

typedef enum lugre_err {
    LUGRE_OK = 0,
    LUGRE_EINVAL = -1,    /* an argument is out of its domain (named in the detail text) */
    LUGRE_ENOMEM = -2,    /* allocation failed */
    LUGRE_ESOLVER = -3,   /* the ODE solver gave up (too much work, convergence, rhs failure) */
    LUGRE_EUNSTABLE = -4, /* a fixed-step explicit method was run past its stability limit */
    LUGRE_ENOTFOUND = -5, /* no such name, preset, session */
    LUGRE_ESTATE = -6,    /* operation not allowed in the current state (precondition) */
    LUGRE_ELIMIT = -7,    /* a quota or size limit was reached */
    LUGRE_EPERM = -8,     /* the caller may not do this */
    LUGRE_EAUTH = -9,     /* the caller is not authenticated */
    LUGRE_EPROTO = -10,   /* malformed or unsupported message */
    LUGRE_ETIMEOUT = -11, /* no answer in time */
    LUGRE_EIO = -12,      /* operating-system I/O failed */
    LUGRE_EUNIMPL = -13,  /* not implemented */
    LUGRE_EINTERNAL = -14 /* a bug: an invariant did not hold */
} lugre_err;

/* Static text naming the code; never NULL, "unknown error" for codes outside the enum. */
const char *lugre_strerror(int code);

#ifdef __cplusplus
}
#endif
#endif

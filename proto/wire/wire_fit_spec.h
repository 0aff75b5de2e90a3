/* wire_fit_spec.h: the daemon's checked reading of a Fit request into the fit engine's types
 * (fit/fit.h): the start (preset and params), the free parameters, bounds, weights and the
 * search's settings, and the trace's columns. Library lugre_wire_fit, apart from lugre_wire
 * because it needs the fit engine, which the client library does not carry. The checks are
 * those of `lugre fit` (lugri_trace_parse's for the columns); a failure returns a negative
 * lugre_err with the offending field and a one-line message, as wire.h's _checked readers. */
#ifndef LUGRI_WIRE_FIT_SPEC_H
#define LUGRI_WIRE_FIT_SPEC_H

#include "fit.h"
#include "wire.h"

/* Everything but the columns into *fs. max_seconds_limit is the daemon's --fit-max-seconds:
 * more is LUGRE_ELIMIT, 0 asks for it. */
int lugri_wire_fit_spec_from_msg_checked(const Lugre__V1__Fit *q, double max_seconds_limit,
                                         lugri_fit_spec *fs, char *field, size_t fieldlen,
                                         char *err, size_t errlen);
/* The columns into *tr (malloc'd; lugri_trace_free also after a failure); LUGRE_ENOMEM. */
int lugri_wire_fit_trace_from_msg_checked(const Lugre__V1__Fit *q, lugri_trace *tr, char *field,
                                          size_t fieldlen, char *err, size_t errlen);

#endif

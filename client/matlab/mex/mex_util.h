/* mex_util.h: what the MEX files of the Octave/MATLAB client share: arguments read and
 * checked, structs built, errors raised. Only the C MEX API (mex.h, mx*, mexErrMsgIdAndTxt),
 * so that the same source builds with Octave's `mkoctfile --mex` and MATLAB's `mex -R2018a`.
 *
 * Raising an error leaves the MEX function at once (a longjmp in Octave, an exception in
 * MATLAB): temporary memory is taken with mxMalloc, which both free after the call, and
 * nothing malloc'd may be held across a call that can raise. */
#ifndef LUGRI_MEX_UTIL_H
#define LUGRI_MEX_UTIL_H

#include <stddef.h>
#include <stdint.h>

#include "mex.h"

#include "lugre/client.h"

/* Raises the error lugre:<code> (code a name such as INVALID_ARGUMENT) with a formatted
 * message; never returns. */
__attribute__((format(printf, 2, 3))) void lugri_mex_fail(const char *code, const char *fmt, ...);
/* Raises what the last call on c said: lugre:<the daemon's ErrorCode name> (or a local
 * name: TIMEOUT, PROTOCOL, ...) with "what: message" and the offending field. */
void lugri_mex_client_fail(const lugre_client *c, const char *what, int rc);
/* The ErrorCode name of a lugre_err found locally (no wire code). */
const char *lugri_mex_code_name(int rc, int wire_code);

/* ---- arguments --------------------------------------------------------------------------- */

/* A real numeric or logical scalar. */
double lugri_mex_double(const mxArray *a, const char *what);
/* A whole number in [0, max] (a double exact below 2^53, or an integer class). */
uint64_t lugri_mex_uint(const mxArray *a, const char *what, uint64_t max);
/* A char row vector (or '' / []) as a NUL-terminated string, mxMalloc'd. */
char *lugri_mex_string(const mxArray *a, const char *what);
/* A scalar struct of parameters (or [] / struct()) as "name=value" strings, mxMalloc'd:
 * numbers written with 17 significant digits (they read back bit for bit), text as it is. */
const char **lugri_mex_params(const mxArray *a, const char *what, size_t *n);
/* Field `name` of the scalar struct a, or NULL when a is empty or has no such field. */
const mxArray *lugri_mex_field(const mxArray *a, const char *name);

/* ---- results ----------------------------------------------------------------------------- */

/* A 1x1 struct with these fields, all [] until set. */
mxArray *lugri_mex_struct(const char *const *names, int n);
void lugri_mex_set(mxArray *s, const char *name, mxArray *v);
void lugri_mex_set_num(mxArray *s, const char *name, double v);
void lugri_mex_set_str(mxArray *s, const char *name, const char *v);
void lugri_mex_set_bool(mxArray *s, const char *name, int v);
/* An n x 1 double column and its data. */
mxArray *lugri_mex_column(size_t n, double **data);

/* Structs of the library's types. */
mxArray *lugri_mex_info(const lugre_session_info *in);
/* A 1 x n struct array of sessions (0 x 0 for none). */
mxArray *lugri_mex_infos(const lugre_session_info *v, size_t n);
mxArray *lugri_mex_metrics(const lugre_metrics *m);
mxArray *lugri_mex_state(const lugre_state *s);
mxArray *lugri_mex_outputs(const lugre_outputs *y);
mxArray *lugri_mex_inputs(const lugre_inputs *in);
/* Events as a struct of columns: step_index, t, kind ('slip', 'stick', 'reversal' in a cell
 * column), direction, x, l, v, z. */
mxArray *lugri_mex_events(const lugre_step_event *e, size_t n);
/* Samples as a struct of columns seq, t, x, v, z, l, F, vp, u. */
mxArray *lugri_mex_samples(const lugre_sample *s, size_t n);

#endif

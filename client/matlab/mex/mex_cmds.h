/* mex_cmds.h: the commands of lugre_mex, the one MEX file of the Octave/MATLAB client, and the
 * table of handles they share. lugre_mex('command', handle, ...) is called by the classdefs
 * lugre.Client and lugre.Subscriber only; a MATLAB value never holds a pointer, only the
 * integer id of a table entry. */
#ifndef LUGRI_MEX_CMDS_H
#define LUGRI_MEX_CMDS_H

#include "mex_util.h"

/* One command: the arguments after the command name. */
typedef void (*lugri_mex_cmd_fn)(int nlhs, mxArray **plhs, int nrhs, const mxArray **prhs);

typedef enum lugri_mex_kind { LUGRI_MEX_CLIENT = 1, LUGRI_MEX_SUBSCRIBER = 2 } lugri_mex_kind;

/* ---- handles (mex_handles.c) ------------------------------------------------------------- */

/* Adds obj to the table; returns its id (never reused while the MEX stays loaded). destroy
 * frees it on remove or when the MEX is cleared. */
uint32_t lugri_mex_handle_add(lugri_mex_kind kind, void *obj, void (*destroy)(void *));
/* The object of id a (a handle of that kind), or raises lugre:CLOSED. */
void *lugri_mex_handle_get(const mxArray *a, lugri_mex_kind kind);
/* Destroys and removes it; 0 when there was none (closing twice is no error). */
int lugri_mex_handle_remove(const mxArray *a, lugri_mex_kind kind);
/* Handles in the table (for the tests: every delete frees its handle). */
size_t lugri_mex_handle_count(void);

/* ---- client commands (mex_client.c) ------------------------------------------------------ */

/* Reads the options struct of a connection (server_key, key, timeout_ms, retries, name,
 * first_timeout_ms, first_retries) and makes a client; raises on failure. */
lugre_client *lugri_mex_connect(const char *endpoint, const mxArray *opts);
void lugri_mex_client_destroy(void *c);

void lugri_mex_cmd_client_new(int nlhs, mxArray **plhs, int nrhs, const mxArray **prhs);
void lugri_mex_cmd_client_close(int nlhs, mxArray **plhs, int nrhs, const mxArray **prhs);
void lugri_mex_cmd_hello(int nlhs, mxArray **plhs, int nrhs, const mxArray **prhs);
void lugri_mex_cmd_create(int nlhs, mxArray **plhs, int nrhs, const mxArray **prhs);
void lugri_mex_cmd_step(int nlhs, mxArray **plhs, int nrhs, const mxArray **prhs);
void lugri_mex_cmd_configure(int nlhs, mxArray **plhs, int nrhs, const mxArray **prhs);
void lugri_mex_cmd_set_inputs(int nlhs, mxArray **plhs, int nrhs, const mxArray **prhs);
void lugri_mex_cmd_get(int nlhs, mxArray **plhs, int nrhs, const mxArray **prhs);
void lugri_mex_cmd_list(int nlhs, mxArray **plhs, int nrhs, const mxArray **prhs);
void lugri_mex_cmd_reset(int nlhs, mxArray **plhs, int nrhs, const mxArray **prhs);
void lugri_mex_cmd_destroy(int nlhs, mxArray **plhs, int nrhs, const mxArray **prhs);
void lugri_mex_cmd_snapshot(int nlhs, mxArray **plhs, int nrhs, const mxArray **prhs);
void lugri_mex_cmd_restore(int nlhs, mxArray **plhs, int nrhs, const mxArray **prhs);
void lugri_mex_cmd_fork(int nlhs, mxArray **plhs, int nrhs, const mxArray **prhs);
void lugri_mex_cmd_read_trace(int nlhs, mxArray **plhs, int nrhs, const mxArray **prhs);
void lugri_mex_cmd_run(int nlhs, mxArray **plhs, int nrhs, const mxArray **prhs);
void lugri_mex_cmd_stop(int nlhs, mxArray **plhs, int nrhs, const mxArray **prhs);
void lugri_mex_cmd_stats(int nlhs, mxArray **plhs, int nrhs, const mxArray **prhs);
void lugri_mex_cmd_counters(int nlhs, mxArray **plhs, int nrhs, const mxArray **prhs);

/* ---- subscriber commands (mex_subscriber.c) ---------------------------------------------- */

void lugri_mex_cmd_sub_new(int nlhs, mxArray **plhs, int nrhs, const mxArray **prhs);
void lugri_mex_cmd_sub_close(int nlhs, mxArray **plhs, int nrhs, const mxArray **prhs);
void lugri_mex_cmd_sub_read(int nlhs, mxArray **plhs, int nrhs, const mxArray **prhs);
void lugri_mex_cmd_sub_stats(int nlhs, mxArray **plhs, int nrhs, const mxArray **prhs);

#endif

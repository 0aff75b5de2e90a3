/* summary.h: the parts of a controller's summary that every program shares: the session, the
 * loop's timing and, in real time, the input lag and the pacing. */
#ifndef LUGRI_CTL_SUMMARY_H
#define LUGRI_CTL_SUMMARY_H

#include <stdio.h>

#include "json_writer.h"
#include "loop.h"

void ctl_summary_text(FILE *f, const ctl_loop_opts *o, const lugre_session_detail *d,
                      const ctl_loop_result *r);
/* Members "session", "preset", "mode", ..., "loop", "realtime" of the open object. */
void ctl_summary_json(jw *w, const ctl_loop_opts *o, const lugre_session_detail *d,
                      const ctl_loop_result *r);

#endif

/* json_out.h: a tiny streaming JSON writer for the programs' summaries (one object on one
 * line). Keys are passed by the caller; NULL inside arrays. Non-finite numbers become null. */
#ifndef LUGRE_JSON_OUT_H
#define LUGRE_JSON_OUT_H

#include <stdint.h>
#include <stdio.h>

#define JW_DEPTH 8

typedef struct jw {
    FILE *f;
    int depth;
    int count[JW_DEPTH]; /* members written at each level, for the commas */
} jw;

void jw_init(jw *w, FILE *f);
void jw_obj(jw *w, const char *key); /* opens { */
void jw_arr(jw *w, const char *key); /* opens [ */
void jw_end(jw *w, char close);      /* '}' or ']' */
void jw_num(jw *w, const char *key, double v);
void jw_u64(jw *w, const char *key, uint64_t v);
void jw_bool(jw *w, const char *key, int v);
void jw_str(jw *w, const char *key, const char *s); /* NULL: null */
void jw_null(jw *w, const char *key);

#endif

/* json_writer.h: the one JSON writer of the programs. Low level: a number (null for NaN and
 * infinities) and an escaped string onto a FILE. On top, a small streaming writer that places
 * the commas: jw_obj/jw_arr open, jw_end closes, members take their key (NULL in arrays). */
#ifndef LUGRI_COMMON_JSON_WRITER_H
#define LUGRI_COMMON_JSON_WRITER_H

#include <stdint.h>
#include <stdio.h>

/* The shortest text that reads back to v, or null when v is not finite. */
void json_put_num(FILE *f, double v);
void json_put_str(FILE *f, const char *s); /* NULL: "" */

#define JW_DEPTH 8

typedef struct jw {
    FILE *f;
    int depth;
    int count[JW_DEPTH]; /* members written at each level, for the commas */
    int digits;          /* significant digits of jw_num, 0: shortest round trip */
} jw;

/* A writer for one document: a newline follows its outermost value. For JSON lines, one
 * jw_init per line. */
void jw_init(jw *w, FILE *f);
void jw_obj(jw *w, const char *key); /* opens { */
void jw_arr(jw *w, const char *key); /* opens [ */
void jw_end(jw *w, char close);      /* '}' or ']'; a newline after the outermost */
void jw_num(jw *w, const char *key, double v);
void jw_u64(jw *w, const char *key, uint64_t v);
void jw_i64(jw *w, const char *key, int64_t v);
void jw_bool(jw *w, const char *key, int v);
void jw_str(jw *w, const char *key, const char *s); /* NULL: null */
void jw_null(jw *w, const char *key);

#endif

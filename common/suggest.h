/* suggest.h: "did you mean": the candidate nearest to a mistyped word by edit distance. */
#ifndef LUGRI_COMMON_SUGGEST_H
#define LUGRI_COMMON_SUGGEST_H

#include <stddef.h>

/* Edit distance of a and b (case-sensitive; a swap of neighbours counts one), 255 for words
 * over 64 characters. */
int suggest_distance(const char *a, const char *b);
/* The candidate closest to word, or NULL when none is close enough (1 edit for words up to 4
 * characters, 2 up to 12, else 3; or word a prefix of it). cands: n names (NULLs skipped). */
const char *suggest_best(const char *word, const char *const *cands, size_t n);
/* The same over an array of structs whose first member is the name: stride in bytes. */
const char *suggest_best_in(const char *word, const void *base, size_t n, size_t stride);
/* 1, with "FLAG WORD: unknown parameter 'NAME'; did you mean ...? (see 'lugre params')" in err
 * (flag NULL: none), when the name before '=' in word is no parameter; else 0. For every
 * program that takes NAME=VALUE (--set, --vary). */
int suggest_param_unknown(const char *flag, const char *word, char *err, size_t errlen);

#endif

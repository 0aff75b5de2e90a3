/* numfmt.h: numbers as the shortest text that reads back to the same double: %.15g or %.16g
 * when that round-trips, else %.17g (0.2, 0.30000000000000004, 1e-300). Every number the
 * programs print for a machine to read (CSV, JSON, `lugre get`) goes through here. */
#ifndef LUGRI_COMMON_NUMFMT_H
#define LUGRI_COMMON_NUMFMT_H

#include <stddef.h>
#include <stdio.h>

#define NUM_BUF 32

/* Writes v into buf (NUM_BUF bytes are enough) and returns buf. */
char *num_format(char *buf, size_t len, double v);
void num_put(FILE *f, double v);
/* The text of v in a buffer that lives until the end of the enclosing full expression's
 * block: printf("%s", NUM_STR(x)). */
#define NUM_STR(v) num_format((char[NUM_BUF]){0}, NUM_BUF, (v))

#endif

/* numfmt.h: numbers as the shortest text that reads back to the same double, bit for bit
 * (0.2, 0.30000000000000004, 1e-300, 5e-324; inf, -inf and nan as printf says them). Every
 * number the programs print for a machine or a person to read (CSV, JSON, MCAP metadata, the
 * commands' text) goes through here. */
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

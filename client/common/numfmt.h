/* numfmt.h: numbers as text that reads back to the same double. */
#ifndef LUGRE_COMMON_NUMFMT_H
#define LUGRE_COMMON_NUMFMT_H

#include <stddef.h>
#include <stdio.h>

/* Writes v into buf (at least 32 bytes) and returns buf. */
char *num_format(char *buf, size_t len, double v);
void num_put(FILE *f, double v);

#endif

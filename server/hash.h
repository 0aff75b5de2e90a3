/* hash.h: FNV-1a over bytes, for hash tables and for telling two requests apart (a check
 * against client bugs, not a MAC). One definition for the registry and the retry cache. */
#ifndef LUGRI_SERVER_HASH_H
#define LUGRI_SERVER_HASH_H

#include <stddef.h>
#include <stdint.h>

uint64_t lugri_fnv1a(const void *bytes, size_t len);

#endif

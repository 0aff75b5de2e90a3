/* mex_handles.c: the table of live clients and subscribers. Ids count up from 1 and are never
 * reused, so a stale id held by a MATLAB value finds nothing instead of another object. The
 * MEX stays locked in memory while the table holds anything (`clear all` would otherwise
 * unload it under live sockets); the table is emptied when Octave or MATLAB exits. */
#include <stdlib.h>

#include "mex_cmds.h"

typedef struct s_entry {
    uint32_t id;
    lugri_mex_kind kind;
    void *obj;
    void (*destroy)(void *);
} s_entry;

/* The MEX's state across calls: MATLAB and Octave call a MEX from one thread. */
static s_entry *s_tab;
static size_t s_n, s_cap;
static uint32_t s_next_id = 1;
static int s_at_exit;

static void s_clear_all(void)
{
    while (s_n > 0) {
        s_entry e = s_tab[--s_n];
        e.destroy(e.obj);
    }
    free(s_tab);
    s_tab = NULL;
    s_cap = 0;
}

uint32_t lugri_mex_handle_add(lugri_mex_kind kind, void *obj, void (*destroy)(void *))
{
    if (!s_at_exit) {
        mexAtExit(s_clear_all);
        s_at_exit = 1;
    }
    if (s_n == s_cap) {
        size_t cap = s_cap ? 2 * s_cap : 16;
        s_entry *t = realloc(s_tab, cap * sizeof *t);
        if (!t) {
            destroy(obj);
            lugri_mex_fail("OUT_OF_MEMORY", "no memory for another handle");
        }
        s_tab = t;
        s_cap = cap;
    }
    if (s_n == 0)
        mexLock();
    s_tab[s_n] = (s_entry){.id = s_next_id++, .kind = kind, .obj = obj, .destroy = destroy};
    return s_tab[s_n++].id;
}

static long s_find(const mxArray *a, lugri_mex_kind kind)
{
    uint64_t id = lugri_mex_uint(a, "handle", UINT32_MAX);
    for (size_t i = 0; i < s_n; i++)
        if (s_tab[i].id == id && s_tab[i].kind == kind)
            return (long)i;
    return -1;
}

void *lugri_mex_handle_get(const mxArray *a, lugri_mex_kind kind)
{
    long i = s_find(a, kind);
    if (i < 0)
        lugri_mex_fail("CLOSED", "this %s is closed",
                       kind == LUGRI_MEX_CLIENT ? "lugre.Client" : "lugre.Subscriber");
    return s_tab[i].obj;
}

int lugri_mex_handle_remove(const mxArray *a, lugri_mex_kind kind)
{
    long i = s_find(a, kind);
    if (i < 0)
        return 0;
    s_entry e = s_tab[i];
    s_tab[i] = s_tab[--s_n];
    e.destroy(e.obj);
    if (s_n == 0)
        mexUnlock();
    return 1;
}

size_t lugri_mex_handle_count(void)
{
    return s_n;
}

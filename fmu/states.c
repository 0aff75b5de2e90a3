/* states.c: the instance's FMU states on a list (see states.h). */
#include "states.h"

#include <stdlib.h>

#define S_STATE_MAGIC 0x4c534d53u /* "LSMS" */

struct lugri_fmu_slot {
    uint32_t magic;
    struct lugri_fmu_slot *next;
    lugri_fmu_state st;
};

static struct lugri_fmu_slot *s_find(lugri_fmu *f, const void *handle)
{
    for (struct lugri_fmu_slot *s = f->states; s; s = s->next)
        if (s == handle && s->magic == S_STATE_MAGIC)
            return s;
    lugri_fmu_fail(f, "not an FMU state of this instance");
    return NULL;
}

static struct lugri_fmu_slot *s_alloc(lugri_fmu *f)
{
    struct lugri_fmu_slot *s = calloc(1, sizeof *s);
    if (!s) {
        lugri_fmu_fail(f, "out of memory");
        return NULL;
    }
    s->magic = S_STATE_MAGIC;
    s->next = f->states;
    f->states = s;
    return s;
}

static void s_free(lugri_fmu *f, struct lugri_fmu_slot *s)
{
    for (struct lugri_fmu_slot **p = &f->states; *p; p = &(*p)->next)
        if (*p == s) {
            *p = s->next;
            break;
        }
    s->magic = 0;
    free(s);
}

/* Stores st in *handle, or in a new state when *handle is NULL. */
static int s_store(lugri_fmu *f, const lugri_fmu_state *st, void **handle)
{
    struct lugri_fmu_slot *s = *handle ? s_find(f, *handle) : s_alloc(f);
    if (!s)
        return -1;
    s->st = *st;
    *handle = s;
    return 0;
}

int lugri_fmu_states_save(lugri_fmu *f, void **handle)
{
    lugri_fmu_state st;
    if (lugri_fmu_get_state(f, &st) != 0)
        return -1;
    return s_store(f, &st, handle);
}

int lugri_fmu_states_restore(lugri_fmu *f, const void *handle)
{
    struct lugri_fmu_slot *s = s_find(f, handle);
    return s ? lugri_fmu_set_state(f, &s->st) : -1;
}

int lugri_fmu_states_release(lugri_fmu *f, void **handle)
{
    if (!*handle)
        return 0;
    struct lugri_fmu_slot *s = s_find(f, *handle);
    if (!s)
        return -1;
    s_free(f, s);
    *handle = NULL;
    return 0;
}

int lugri_fmu_states_size(lugri_fmu *f, const void *handle, size_t *size)
{
    if (!s_find(f, handle))
        return -1;
    *size = lugri_fmu_serialized_size();
    return 0;
}

int lugri_fmu_states_serialize(lugri_fmu *f, const void *handle, void *buf, size_t size)
{
    struct lugri_fmu_slot *s = s_find(f, handle);
    if (!s || !buf)
        return -1;
    return lugri_fmu_serialize(f, &s->st, buf, size);
}

int lugri_fmu_states_deserialize(lugri_fmu *f, const void *buf, size_t size, void **handle)
{
    lugri_fmu_state st;
    if (lugri_fmu_deserialize(f, buf, size, &st) != 0)
        return -1;
    return s_store(f, &st, handle);
}

void lugri_fmu_states_free_all(lugri_fmu *f)
{
    while (f->states)
        s_free(f, f->states);
}

/* deadline_heap.c: see deadline_heap.h. */
#include <stdlib.h>

#include "deadline_heap.h"
#include "lugre/error.h"

void lugri_deadline_init(lugri_deadline *d)
{
    d->due_ns = 0;
    d->seq = 0;
    d->idx = LUGRI_DEADLINE_NONE;
}

void lugri_deadline_heap_init(lugri_deadline_heap *h)
{
    h->v = NULL;
    h->n = h->cap = 0;
    h->next_seq = 0;
}

void lugri_deadline_heap_free(lugri_deadline_heap *h)
{
    for (size_t i = 0; i < h->n; i++)
        h->v[i]->idx = LUGRI_DEADLINE_NONE;
    free(h->v);
    lugri_deadline_heap_init(h);
}

int lugri_deadline_heap_reserve(lugri_deadline_heap *h, size_t n)
{
    if (n <= h->cap)
        return LUGRE_OK;
    size_t nc = h->cap ? h->cap : 16;
    while (nc < n)
        nc *= 2;
    lugri_deadline **nv = realloc(h->v, nc * sizeof *nv);
    if (!nv)
        return LUGRE_ENOMEM;
    h->v = nv;
    h->cap = nc;
    return LUGRE_OK;
}

static int s_before(const lugri_deadline *a, const lugri_deadline *b)
{
    return a->due_ns < b->due_ns || (a->due_ns == b->due_ns && a->seq < b->seq);
}

static void s_place(lugri_deadline_heap *h, size_t i, lugri_deadline *d)
{
    h->v[i] = d;
    d->idx = i;
}

static void s_up(lugri_deadline_heap *h, size_t i)
{
    lugri_deadline *d = h->v[i];
    while (i > 0) {
        size_t p = (i - 1) / 2;
        if (!s_before(d, h->v[p]))
            break;
        s_place(h, i, h->v[p]);
        i = p;
    }
    s_place(h, i, d);
}

static void s_down(lugri_deadline_heap *h, size_t i)
{
    lugri_deadline *d = h->v[i];
    for (;;) {
        size_t c = 2 * i + 1;
        if (c >= h->n)
            break;
        if (c + 1 < h->n && s_before(h->v[c + 1], h->v[c]))
            c++;
        if (!s_before(h->v[c], d))
            break;
        s_place(h, i, h->v[c]);
        i = c;
    }
    s_place(h, i, d);
}

int lugri_deadline_heap_set(lugri_deadline_heap *h, lugri_deadline *d, int64_t due_ns)
{
    d->seq = h->next_seq++;
    if (d->idx != LUGRI_DEADLINE_NONE && d->idx < h->n && h->v[d->idx] == d) {
        int64_t old = d->due_ns;
        d->due_ns = due_ns;
        if (due_ns < old)
            s_up(h, d->idx);
        else
            s_down(h, d->idx);
        return LUGRE_OK;
    }
    if (h->n == h->cap && lugri_deadline_heap_reserve(h, h->n + 1) != LUGRE_OK)
        return LUGRE_ENOMEM;
    d->due_ns = due_ns;
    h->v[h->n] = d;
    d->idx = h->n++;
    s_up(h, d->idx);
    return LUGRE_OK;
}

void lugri_deadline_heap_remove(lugri_deadline_heap *h, lugri_deadline *d)
{
    size_t i = d->idx;
    if (i == LUGRI_DEADLINE_NONE || i >= h->n || h->v[i] != d)
        return;
    d->idx = LUGRI_DEADLINE_NONE;
    lugri_deadline *last = h->v[--h->n];
    if (i == h->n)
        return;
    s_place(h, i, last);
    if (i > 0 && s_before(last, h->v[(i - 1) / 2]))
        s_up(h, i);
    else
        s_down(h, i);
}

lugri_deadline *lugri_deadline_heap_top(const lugri_deadline_heap *h)
{
    return h->n ? h->v[0] : NULL;
}

/* fault.c: see fault.h. */
#include <stdlib.h>
#include <string.h>

#include "fault.h"
#include "lugre/error.h"
#include "clock.h"

/* A reply held back by delay_ms. */
typedef struct s_held {
    double due_ms;
    uint8_t id[256];
    size_t id_len;
    int delim;
    uint8_t *data;
    size_t len;
} s_held;

struct lugri_fault {
    lugri_fault_config cfg;
    const lugri_log *log;
    uint64_t rng; /* xorshift64 state of the drop draw */
    s_held *held;
    size_t n, cap;
    uint64_t sent; /* replies not dropped so far: the first cfg.delay_after go out at once */
};

int lugri_fault_active(const lugri_fault_config *c)
{
    return c && (c->drop_replies > 0 || c->delay_ms > 0);
}

int lugri_fault_new(lugri_fault **out, const lugri_fault_config *c, const lugri_log *log)
{
    *out = NULL;
    if (!lugri_fault_active(c))
        return LUGRE_OK;
    lugri_fault *f = calloc(1, sizeof *f);
    if (!f)
        return LUGRE_ENOMEM;
    f->cfg = *c;
    f->log = log;
    f->rng = 0x9E3779B97F4A7C15ull ^ c->seed;
    LOG_WARN(log, "TEST-ONLY fault injection is on: drop %.3g of replies, delay %u ms",
             c->drop_replies, c->delay_ms);
    *out = f;
    return LUGRE_OK;
}

void lugri_fault_destroy(lugri_fault **fp)
{
    if (!fp || !*fp)
        return;
    lugri_fault *f = *fp;
    for (size_t i = 0; i < f->n; i++)
        free(f->held[i].data);
    free(f->held);
    free(f);
    *fp = NULL;
}

static uint64_t s_rand(lugri_fault *f)
{
    uint64_t x = f->rng;
    x ^= x << 13;
    x ^= x >> 7;
    x ^= x << 17;
    return f->rng = x;
}

void lugri_fault_reply(lugri_fault *f, const void *id, size_t id_len, int delim, uint8_t *data,
                       size_t len, lugri_fault_send_fn send, void *ud)
{
    if (f->cfg.drop_replies > 0 &&
        (double)(s_rand(f) >> 11) / 9007199254740992.0 < f->cfg.drop_replies) {
        LOG_DEBUG(f->log, "fault injection: reply of %zu bytes dropped", len);
        free(data);
        return;
    }
    if (f->cfg.delay_ms == 0 || f->sent++ < f->cfg.delay_after || id_len > sizeof f->held[0].id) {
        send(ud, id, id_len, delim, data, len);
        return;
    }
    if (f->n == f->cap) {
        size_t nc = f->cap ? f->cap * 2 : 16;
        s_held *nh = realloc(f->held, nc * sizeof *nh);
        if (!nh) {
            send(ud, id, id_len, delim, data, len);
            return;
        }
        f->held = nh;
        f->cap = nc;
    }
    s_held *h = &f->held[f->n++];
    h->due_ms = lugri_mono_ms() + f->cfg.delay_ms;
    memcpy(h->id, id, id_len);
    h->id_len = id_len;
    h->delim = delim;
    h->data = data;
    h->len = len;
}

int lugri_fault_flush(lugri_fault *f, int all, int max_wait_ms, lugri_fault_send_fn send, void *ud)
{
    double now = lugri_mono_ms(), next = max_wait_ms;
    size_t k = 0;
    for (size_t i = 0; i < f->n; i++) {
        s_held *h = &f->held[i];
        if (all || h->due_ms <= now) {
            send(ud, h->id, h->id_len, h->delim, h->data, h->len);
        } else {
            if (h->due_ms - now < next)
                next = h->due_ms - now;
            f->held[k++] = *h;
        }
    }
    f->n = k;
    return f->n ? (int)next + 1 : max_wait_ms;
}

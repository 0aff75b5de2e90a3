/* test_exact.c: a session's bits depend only on its requests (docs/state.md), for one method
 * (the argument: bdf, dopri5, dirk or rk4; CTest runs each). Through the in-process service,
 * request bytes in and reply bytes out as the daemon does:
 *   - a fork continues bit for bit as its origin, after 500 and after 50,000 steps;
 *   - a session brought back from --state-dir by a restart of the service continues bit for
 *     bit as an uninterrupted twin in a service that never stopped;
 *   - restoring a snapshot in place and stepping reproduces itself;
 *   - the sizes of the Step requests do not matter.
 * Every comparison is memcmp on the doubles of the state (and the outputs, time and metrics).
 * The histories change inputs and parameters and cross the fixed restart schedule
 * (LUGRE_RESTART_EVERY), so the snapshots fall between restart points. */
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <setjmp.h>
#include <cmocka.h>

#include <dirent.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "codec.h"
#include "dispatch.h"
#include "service.h"
#include "support/fs.h"
#include "support/requests.h"

static lugre_method g_method = LUGRE_METHOD_BDF;

/* ---- an in-process service ------------------------------------------------------------ */

typedef struct world {
    lugri_service *svc;
    lugri_log log;
    char dir[256]; /* "" : no --state-dir */
    uint64_t next_id;
} world;

static void s_open(world *w)
{
    static FILE *devnull;
    if (!devnull)
        devnull = fopen("/dev/null", "w");
    w->log.out = devnull;
    lugre_server_config c;
    req_config(&c);
    snprintf(c.state_dir, sizeof c.state_dir, "%s", w->dir);
    c.checkpoint_interval_s = 3600; /* only the clean stop writes */
    c.max_step_ms = 3600000;        /* a slow machine never cuts a Step short */
    assert_int_equal(req_service_new(&w->svc, &c, &w->log), LUGRE_OK);
}

static void s_close(world *w)
{
    lugri_service_destroy(&w->svc);
}

static Lugre__V1__Reply *s_rq(world *w, Lugre__V1__Request *q)
{
    q->request_id = ++w->next_id;
    Lugre__V1__Reply *r = req_dispatch(w->svc, q, "test-key", NULL, NULL, NULL);
    assert_non_null(r);
    if (r->error && r->error->code)
        fail_msg("request %d: %s", (int)q->body_case, r->error->message);
    return r;
}

static uint32_t s_create(world *w)
{
    Lugre__V1__Request q = LUGRE__V1__REQUEST__INIT;
    Lugre__V1__Create c = LUGRE__V1__CREATE__INIT;
    Lugre__V1__SolverSettings so = LUGRE__V1__SOLVER_SETTINGS__INIT;
    so.method = (Lugre__V1__Method)g_method;
    so.dt = 1e-3;
    so.fixed_step = g_method == LUGRE_METHOD_RK4 ? 5e-4 : 0;
    c.solver = &so;
    c.preset = (char *)"paper-fig4";
    q.body_case = LUGRE__V1__REQUEST__BODY_CREATE;
    q.create = &c;
    Lugre__V1__Reply *r = s_rq(w, &q);
    uint32_t id = r->create->info->id;
    lugre__v1__reply__free_unpacked(r, NULL);
    return id;
}

static lugri_session *s_get(world *w, uint32_t id)
{
    lugri_session *s = lugri_registry_get(w->svc->reg, id);
    assert_non_null(s);
    return s;
}

static uint64_t s_index(world *w, uint32_t id)
{
    return lugre_sim_step_index(lugri_session_sim(s_get(w, id)));
}

/* Steps to index `to` in requests of `chunk` steps (the last one shorter). */
static void s_step_to(world *w, uint32_t id, uint64_t to, uint32_t chunk)
{
    for (uint64_t at = s_index(w, id); at < to; at = s_index(w, id)) {
        Lugre__V1__Request q;
        Lugre__V1__Step s;
        req_step(&q, &s, id, at, to - at < chunk ? (uint32_t)(to - at) : chunk);
        lugre__v1__reply__free_unpacked(s_rq(w, &q), NULL);
    }
}

static void s_set_inputs(world *w, uint32_t id, double vp, double u)
{
    Lugre__V1__Request q = LUGRE__V1__REQUEST__INIT;
    Lugre__V1__SetInputs si = LUGRE__V1__SET_INPUTS__INIT;
    Lugre__V1__Inputs in = LUGRE__V1__INPUTS__INIT;
    in.vp = vp, in.u = u;
    si.session_id = id, si.inputs = &in;
    q.body_case = LUGRE__V1__REQUEST__BODY_SET_INPUTS;
    q.set_inputs = &si;
    lugre__v1__reply__free_unpacked(s_rq(w, &q), NULL);
}

static void s_configure(world *w, uint32_t id, const char *name, double value)
{
    Lugre__V1__Request q = LUGRE__V1__REQUEST__INIT;
    Lugre__V1__Configure cf = LUGRE__V1__CONFIGURE__INIT;
    Lugre__V1__Param p = LUGRE__V1__PARAM__INIT, *pp = &p;
    p.name = (char *)name, p.value = value;
    cf.session_id = id, cf.n_params = 1, cf.params = &pp;
    q.body_case = LUGRE__V1__REQUEST__BODY_CONFIGURE;
    q.configure = &cf;
    lugre__v1__reply__free_unpacked(s_rq(w, &q), NULL);
}

/* The snapshot blob (malloc'd) in *len bytes. */
static uint8_t *s_snapshot(world *w, uint32_t id, size_t *len)
{
    Lugre__V1__Request q;
    Lugre__V1__SessionRef ref;
    req_ref(&q, &ref, LUGRE__V1__REQUEST__BODY_SNAPSHOT, id);
    Lugre__V1__Reply *r = s_rq(w, &q);
    *len = r->snapshot->snapshot.len;
    uint8_t *b = malloc(*len);
    assert_non_null(b);
    memcpy(b, r->snapshot->snapshot.data, *len);
    lugre__v1__reply__free_unpacked(r, NULL);
    return b;
}

/* Restores into session `into` (0: a new one); returns the session's id. */
static uint32_t s_restore(world *w, const uint8_t *blob, size_t len, uint32_t into)
{
    Lugre__V1__Request q = LUGRE__V1__REQUEST__INIT;
    Lugre__V1__Restore rs = LUGRE__V1__RESTORE__INIT;
    rs.snapshot.data = (uint8_t *)blob, rs.snapshot.len = len;
    rs.session_id = into;
    q.body_case = LUGRE__V1__REQUEST__BODY_RESTORE;
    q.restore = &rs;
    Lugre__V1__Reply *r = s_rq(w, &q);
    uint32_t id = r->restore->info->id;
    lugre__v1__reply__free_unpacked(r, NULL);
    return id;
}

/* What must be the same bit for bit: the state, time, index, outputs and metrics. */
typedef struct bits {
    uint64_t index;
    double t;
    lugre_state s;
    lugre_outputs y;
    lugre_metrics m;
} bits;

static void s_bits(world *w, uint32_t id, bits *b)
{
    const lugre_sim *sim = lugri_session_sim(s_get(w, id));
    memset(b, 0, sizeof *b);
    b->index = lugre_sim_step_index(sim);
    b->t = lugre_sim_time(sim);
    lugre_sim_state(sim, &b->s);
    lugre_sim_outputs(sim, &b->y);
    lugre_sim_metrics(sim, &b->m);
    assert_true(lugre_sim_exact(sim));
}

static void s_assert_same(const bits *a, const bits *b, const char *what)
{
    if (a->index != b->index)
        fail_msg("%s: step index %llu vs %llu", what, (unsigned long long)a->index,
                 (unsigned long long)b->index);
    if (memcmp(&a->s, &b->s, sizeof a->s) != 0 || memcmp(&a->y, &b->y, sizeof a->y) != 0 ||
        memcmp(&a->t, &b->t, sizeof a->t) != 0)
        fail_msg("%s (%s, step %llu): x %.17g vs %.17g, v %.17g vs %.17g, z %.17g vs %.17g", what,
                 lugre_method_name(g_method), (unsigned long long)a->index, a->s.x, b->s.x, a->s.v,
                 b->s.v, a->s.z, b->s.z);
    /* the metrics field by field (the struct has padding) */
    const lugre_metrics *p = &a->m, *q = &b->m;
    double dp[] = {p->first_breakaway,        p->period,        p->stick_time,    p->slip_time,
                   p->displacement_per_cycle, p->peak_velocity, p->mean_velocity, p->max_friction,
                   p->max_elongation,         p->time_in_stick};
    double dq[] = {q->first_breakaway,        q->period,        q->stick_time,    q->slip_time,
                   q->displacement_per_cycle, q->peak_velocity, q->mean_velocity, q->max_friction,
                   q->max_elongation,         q->time_in_stick};
    if (memcmp(dp, dq, sizeof dp) != 0 || p->cycles != q->cycles ||
        p->breakaways != q->breakaways || p->sticking != q->sticking)
        fail_msg("%s (%s): metrics differ", what, lugre_method_name(g_method));
}

/* The history before the snapshot: steps, a change of inputs, a parameter patch, an input
 * resent unchanged (no restart), then past a scheduled restart to a point between two. */
static void s_history(world *w, uint32_t id, uint32_t chunk)
{
    s_step_to(w, id, 700, chunk);
    s_set_inputs(w, id, 1.5, 0.2);
    s_step_to(w, id, 1100, chunk);
    s_configure(w, id, "sigma2", 0.05);
    s_step_to(w, id, 1500, chunk);
    s_set_inputs(w, id, 1.5, 0.2);
    s_step_to(w, id, 1100 + LUGRE_RESTART_EVERY + 437, chunk);
}

/* ---- the four guarantees -------------------------------------------------------------- */

static void test_fork(void **state)
{
    (void)state;
    world w = {0};
    s_open(&w);
    uint32_t a = s_create(&w);
    s_history(&w, a, 250);
    size_t len;
    uint8_t *blob = s_snapshot(&w, a, &len);
    uint32_t f = s_restore(&w, blob, len, 0);
    free(blob);
    assert_int_not_equal(f, a);
    uint64_t at = s_index(&w, a);
    bits ba, bf;
    s_bits(&w, a, &ba);
    s_bits(&w, f, &bf);
    s_assert_same(&ba, &bf, "fork at once");
    s_step_to(&w, a, at + 500, 100);
    s_step_to(&w, f, at + 500, 500);
    s_bits(&w, a, &ba);
    s_bits(&w, f, &bf);
    s_assert_same(&ba, &bf, "origin vs fork after 500 steps");
    s_step_to(&w, a, at + 50000, 10000);
    s_step_to(&w, f, at + 50000, 7777);
    s_bits(&w, a, &ba);
    s_bits(&w, f, &bf);
    s_assert_same(&ba, &bf, "origin vs fork after 50,000 steps");
    s_close(&w);
}

static void test_restart_vs_twin(void **state)
{
    (void)state;
    world w = {0}, twin = {0};
    assert_non_null(fs_temp_dir(w.dir, sizeof w.dir, "lugre-exact"));
    s_open(&w);
    s_open(&twin);
    uint32_t a = s_create(&w), b = s_create(&twin);
    s_history(&w, a, 300);
    s_history(&twin, b, 300);
    uint64_t at = s_index(&w, a);
    s_close(&w); /* a clean stop writes every session to --state-dir */
    s_open(&w);  /* and a new service reads them back */
    bits ba, bb;
    s_bits(&w, a, &ba);
    s_bits(&twin, b, &bb);
    s_assert_same(&ba, &bb, "restarted at once");
    s_step_to(&w, a, at + 500, 500);
    s_step_to(&twin, b, at + 500, 500);
    s_bits(&w, a, &ba);
    s_bits(&twin, b, &bb);
    s_assert_same(&ba, &bb, "restarted vs uninterrupted twin after 500 steps");
    s_step_to(&w, a, at + 5000, 5000);
    s_step_to(&twin, b, at + 5000, 5000);
    s_bits(&w, a, &ba);
    s_bits(&twin, b, &bb);
    s_assert_same(&ba, &bb, "restarted vs uninterrupted twin after 5000 steps");
    s_close(&w);
    s_close(&twin);
    fs_rm_rf(w.dir);
}

static void test_restore_in_place(void **state)
{
    (void)state;
    world w = {0};
    s_open(&w);
    uint32_t a = s_create(&w);
    s_history(&w, a, 1000);
    uint64_t at = s_index(&w, a);
    size_t len;
    uint8_t *blob = s_snapshot(&w, a, &len);
    s_step_to(&w, a, at + 500, 500);
    bits first, again;
    s_bits(&w, a, &first);
    assert_int_equal(s_restore(&w, blob, len, a), a);
    assert_int_equal(s_index(&w, a), at);
    s_step_to(&w, a, at + 500, 500);
    s_bits(&w, a, &again);
    s_assert_same(&first, &again, "snapshot, step, restore in place, step");
    /* and once more, the restore right after the snapshot's own restore */
    assert_int_equal(s_restore(&w, blob, len, a), a);
    assert_int_equal(s_restore(&w, blob, len, a), a);
    s_step_to(&w, a, at + 500, 7);
    s_bits(&w, a, &again);
    s_assert_same(&first, &again, "restored twice, stepped in sevens");
    free(blob);
    s_close(&w);
}

static void test_step_sizes(void **state)
{
    (void)state;
    world w = {0};
    s_open(&w);
    uint32_t a = s_create(&w), b = s_create(&w), c = s_create(&w);
    s_history(&w, a, 1);
    s_history(&w, b, 13);
    s_history(&w, c, 100000);
    uint64_t at = s_index(&w, a);
    s_step_to(&w, a, at + 1500, 1);
    s_step_to(&w, b, at + 1500, 999);
    s_step_to(&w, c, at + 1500, 100000);
    bits ba, bb, bc;
    s_bits(&w, a, &ba);
    s_bits(&w, b, &bb);
    s_bits(&w, c, &bc);
    s_assert_same(&ba, &bb, "Steps of 1 vs of 13 and 999");
    s_assert_same(&ba, &bc, "Steps of 1 vs whole spans");
    s_close(&w);
}

int main(int argc, char **argv)
{
    if (argc > 1 && lugre_method_from_name(argv[1], &g_method) != LUGRE_OK) {
        fprintf(stderr, "usage: %s [bdf|dopri5|dirk|rk4]\n", argv[0]);
        return 2;
    }
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_fork),
        cmocka_unit_test(test_restart_vs_twin),
        cmocka_unit_test(test_restore_in_place),
        cmocka_unit_test(test_step_sizes),
    };
    return cmocka_run_group_tests_name(lugre_method_name(g_method), tests, NULL, NULL);
}

/* test_noalloc.c: the core takes all its memory in lugre_sim_new(): stepping, new inputs,
 * parameter patches, reset and save/restore allocate nothing, with every method.
 *
 * The test binary defines malloc/calloc/realloc/free itself; ELF interposition routes every
 * allocation of the process through them, SUNDIALS' shared libraries included, and they
 * count while `counting` is set before forwarding to glibc. (Not built under AddressSanitizer,
 * which owns malloc.) */
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <setjmp.h>
#include <cmocka.h>

#include "lugre/sim.h"

extern void *__libc_malloc(size_t);
extern void *__libc_calloc(size_t, size_t);
extern void *__libc_realloc(void *, size_t);
extern void __libc_free(void *);

static int counting;
static long allocations;

void *malloc(size_t n);
void *calloc(size_t n, size_t m);
void *realloc(void *p, size_t n);
void free(void *p);

void *malloc(size_t n)
{
    allocations += counting;
    return __libc_malloc(n);
}

void *calloc(size_t n, size_t m)
{
    allocations += counting;
    return __libc_calloc(n, m);
}

void *realloc(void *p, size_t n)
{
    allocations += counting;
    return __libc_realloc(p, n);
}

void free(void *p)
{
    allocations += counting && p;
    __libc_free(p);
}

/* Reference: zero allocations counted over a busy window of every method. */
static void step_loop_allocates_nothing(void **st)
{
    (void)st;
    for (int method = 0; method < LUGRE_METHOD_COUNT; method++) {
        lugre_model m;
        char err[256];
        lugre_model_default(&m);
        lugre_solver_opts o;
        lugre_solver_opts_default(&o);
        o.method = (lugre_method)method;
        if (o.method == LUGRE_METHOD_RK4)
            o.fixed_step = 1e-4;
        lugre_sim *s = NULL;
        assert_int_equal(lugre_sim_new(&s, &m, &o, err, sizeof err), LUGRE_OK);
        lugre_step_out out;
        lugre_sim_saved saved;
        lugre_metrics mt;
        assert_int_equal(lugre_sim_step(s, &out, err, sizeof err), LUGRE_OK); /* warm */
        counting = 1;
        allocations = 0;
        for (int i = 0; i < 300; i++) {
            if (i % 50 == 10) {
                lugre_inputs in = {.vp = 1.0 + 0.01 * i, .u = 0.1};
                assert_int_equal(lugre_sim_set_inputs(s, &in, err, sizeof err), LUGRE_OK);
            }
            if (i == 120) {
                lugre_params p = *lugre_sim_params(s);
                p.sigma2 = 0.2;
                uint32_t ver;
                assert_int_equal(lugre_sim_configure(s, &p, &ver, err, sizeof err), LUGRE_OK);
            }
            if (i == 200)
                lugre_sim_save(s, &saved);
            assert_int_equal(lugre_sim_step(s, &out, err, sizeof err), LUGRE_OK);
        }
        assert_int_equal(lugre_sim_restore(s, &saved, err, sizeof err), LUGRE_OK);
        lugre_sim_metrics(s, &mt);
        lugre_sim_reset(s);
        assert_int_equal(lugre_sim_step(s, &out, err, sizeof err), LUGRE_OK);
        counting = 0;
        if (allocations != 0)
            fail_msg("method %s: %ld allocations inside the step loop", lugre_method_name(o.method),
                     allocations);
        lugre_sim_destroy(&s);
    }
}

/* Reference: the counter itself works (a test that cannot fail proves nothing). */
static void counter_sees_allocations(void **st)
{
    (void)st;
    counting = 1;
    allocations = 0;
    lugre_model m;
    lugre_model_default(&m);
    lugre_solver_opts o;
    lugre_solver_opts_default(&o);
    lugre_sim *s = NULL;
    char err[64];
    assert_int_equal(lugre_sim_new(&s, &m, &o, err, sizeof err), LUGRE_OK);
    lugre_sim_destroy(&s);
    counting = 0;
    assert_true(allocations > 2);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(counter_sees_allocations),
        cmocka_unit_test(step_loop_allocates_nothing),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}

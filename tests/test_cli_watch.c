/* test_cli_watch.c: `lugre watch` owes every sample from where it starts, also those the
 * stream published before its SUB had joined and after which nothing came (the quiet end of a
 * session). The stream endpoint given is a closed loopback port, so the stream brings nothing
 * at all and every sample must come from the ring: deterministic, whatever the machine's load.
 * argv[1] lugre, argv[2] lugred. */
#include <setjmp.h>
#include <signal.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <time.h>
#include <unistd.h>

#include <cmocka.h>

#include "support/proc.h"

static const char *s_lugre, *s_lugred;

/* The whole file, NUL-terminated (NULL when unreadable). */
static char *s_slurp(const char *path)
{
    FILE *f = fopen(path, "r");
    if (!f)
        return NULL;
    char *buf = calloc(1, 1 << 20);
    if (buf && fread(buf, 1, (1 << 20) - 1, f) == 0 && ferror(f)) {
        free(buf);
        buf = NULL;
    }
    fclose(f);
    return buf;
}

static size_t s_rows(const char *path)
{
    char *text = s_slurp(path);
    size_t n = 0;
    for (const char *p = text; p && *p; p++)
        n += p[0] == '\n' && p[1] >= '0' && p[1] <= '9';
    free(text);
    return n;
}

static void test_watch_fills_a_quiet_end_from_the_ring(void **state)
{
    (void)state;
    proc_daemon d;
    assert_int_equal(proc_lugred_start(&d, s_lugred, "warn", NULL, NULL, 20), 0);
    proc_result r;
    char *create[] = {(char *)s_lugre, "--server", d.rpc, "create",
                      "--stream",      "--batch",  "10",  NULL};
    assert_int_equal(proc_run(create, &r, 60), 0);
    assert_int_equal(r.status, 0);
    char id[32];
    snprintf(id, sizeof id, "%ld", strtol(r.out, NULL, 10));
    proc_result_free(&r);

    char out[256], stream[64];
    snprintf(out, sizeof out, "%s/lugre-watch-%ld.csv",
             getenv("TMPDIR") ? getenv("TMPDIR") : "/tmp", (long)getpid());
    snprintf(stream, sizeof stream, "tcp://127.0.0.1:%u", proc_free_port());
    pid_t w = fork();
    assert_true(w >= 0);
    if (w == 0) {
        if (!freopen(out, "w", stdout))
            _exit(127);
        execl(s_lugre, s_lugre, "--server", d.rpc, "--stream", stream, "watch", "--count", "50",
              "--idle", "60000", id, (char *)NULL);
        _exit(127);
    }
    /* the header is printed once watch has asked where the session is (step 0) */
    char *head = NULL;
    for (int i = 0; i < 600 && !((head = s_slurp(out)) && strstr(head, "t,x")); i++) {
        free(head);
        head = NULL;
        nanosleep(&(struct timespec){0, 50 * 1000 * 1000}, NULL);
    }
    assert_non_null(head);
    free(head);
    char *step[] = {(char *)s_lugre, "--server", d.rpc, "step", "--count", "50",
                    "--expect",      "0",        id,    NULL};
    assert_int_equal(proc_run(step, &r, 60), 0);
    assert_int_equal(r.status, 0);
    proc_result_free(&r);
    /* watch exits once it has the 50 samples; 60 s is a generous deadline, not a timing */
    int status = -1;
    for (int i = 0; i < 1200 && waitpid(w, &status, WNOHANG) == 0; i++)
        nanosleep(&(struct timespec){0, 50 * 1000 * 1000}, NULL);
    if (waitpid(w, &status, WNOHANG) == 0) {
        kill(w, SIGKILL);
        waitpid(w, &status, 0);
        fail_msg("lugre watch did not finish: %zu of 50 rows", s_rows(out));
    }
    assert_true(WIFEXITED(status) && WEXITSTATUS(status) == 0);
    assert_int_equal(s_rows(out), 50);
    unlink(out);
    assert_int_equal(proc_daemon_stop(&d), 0);
}

int main(int argc, char **argv)
{
    if (argc < 3) {
        fprintf(stderr, "usage: test_cli_watch LUGRE LUGRED\n");
        return 2;
    }
    s_lugre = argv[1];
    s_lugred = argv[2];
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_watch_fills_a_quiet_end_from_the_ring),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}

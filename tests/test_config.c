/* test_config.c: the daemon's option table (server/config.c): defaults, environment, flags,
 * bounds, relations, and the --help text generated from the table. */
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <setjmp.h>
#include <cmocka.h>

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "config.h"

#define ERRLEN 256

/* The parse of lugred's command line; the test-only faults land in s_fault. */
static lugri_fault_config s_fault;

static int parse(lugre_server_config *c, char **argv, char **envp, lugri_config_action *act,
                 char *err)
{
    int argc = 0;
    while (argv && argv[argc])
        argc++;
    lugri_daemon_config d;
    int rc = lugri_config_parse(&d, argc, argv, envp, act, err, ERRLEN);
    *c = d.server;
    s_fault = d.fault;
    return rc;
}

static void test_defaults(void **state)
{
    (void)state;
    lugre_server_config c;
    lugre_server_config_default(&c);
    /* the values server.h documents */
    assert_string_equal(c.rpc_endpoint, "tcp://127.0.0.1:5555");
    assert_string_equal(c.pub_endpoint, "tcp://127.0.0.1:5556");
    assert_int_equal(c.max_message_bytes, 1u << 20);
    assert_int_equal(c.max_sessions, 100000);
    assert_int_equal(c.max_sessions_per_client, 20000);
    assert_int_equal(c.max_steps_per_request, 100000);
    assert_int_equal(c.max_samples_per_batch, 4096);
    assert_int_equal(c.default_batch_samples, 256);
    assert_int_equal(c.default_ring_capacity, 65536);
    assert_int_equal(c.max_ring_capacity, 1u << 22);
    assert_int_equal(c.default_idle_timeout_s, 0);
    assert_true(c.run_slice_ms == 5.0);
    assert_int_equal(c.log_level, LUGRE_LOG_INFO);
    char err[ERRLEN];
    assert_int_equal(lugri_config_validate(&c, err, sizeof err), LUGRE_OK);
    /* parsing nothing gives the defaults */
    lugre_server_config p;
    lugri_config_action act;
    char *argv[] = {"lugred", NULL};
    assert_int_equal(parse(&p, argv, NULL, &act, err), LUGRE_OK);
    assert_int_equal(act, LUGRI_CONFIG_RUN);
    assert_memory_equal(&p, &c, sizeof c);
    /* the test-only faults are off by default, and not in the public configuration */
    assert_true(s_fault.drop_replies == 0.0);
    assert_int_equal(s_fault.delay_ms, 0);
    assert_false(lugri_fault_active(&s_fault));
}

static void test_env_then_flags(void **state)
{
    (void)state;
    lugre_server_config c;
    lugri_config_action act;
    char err[ERRLEN];
    char *envp[] = {"PATH=/bin",
                    "LUGRED_RPC=tcp://127.0.0.1:6000",
                    "LUGRED_LOG_LEVEL=debug",
                    "LUGRED_MAX_SESSIONS=500",
                    "LUGRED_RPCX=ignored",
                    NULL};
    char *argv[] = {"lugred", NULL};
    assert_int_equal(parse(&c, argv, envp, &act, err), LUGRE_OK);
    assert_string_equal(c.rpc_endpoint, "tcp://127.0.0.1:6000");
    assert_int_equal(c.log_level, LUGRE_LOG_DEBUG);
    assert_int_equal(c.max_sessions, 500);
    /* flags win over the environment, in both spellings */
    char *argv2[] = {"lugred",
                     "--rpc",
                     "ipc:///tmp/x",
                     "--max-sessions=700",
                     "--run-slice-ms",
                     "2.5",
                     "--fault-drop-replies",
                     "0.25",
                     NULL};
    assert_int_equal(parse(&c, argv2, envp, &act, err), LUGRE_OK);
    assert_string_equal(c.rpc_endpoint, "ipc:///tmp/x");
    assert_int_equal(c.max_sessions, 700);
    assert_true(c.run_slice_ms == 2.5);
    assert_true(s_fault.drop_replies == 0.25);
    assert_int_equal(c.log_level, LUGRE_LOG_DEBUG);
}

static void expect_error(char **argv, char **envp, const char *needle)
{
    lugre_server_config c;
    lugri_config_action act;
    char err[ERRLEN] = "";
    assert_int_equal(parse(&c, argv, envp, &act, err), LUGRE_EINVAL);
    if (!strstr(err, needle)) {
        print_error("error '%s' does not mention '%s'\n", err, needle);
        fail();
    }
}

static void test_bad_values(void **state)
{
    (void)state;
    char *a1[] = {"lugred", "--max-sessions", "0", NULL};
    expect_error(a1, NULL, "--max-sessions");
    char *a2[] = {"lugred", "--max-sessions", "12abc", NULL};
    expect_error(a2, NULL, "not a number");
    char *a3[] = {"lugred", "--max-sessions", "1.5", NULL};
    expect_error(a3, NULL, "whole number");
    char *a4[] = {"lugred", "--no-such-option", NULL};
    expect_error(a4, NULL, "unknown option");
    char *a5[] = {"lugred", "--rpc", NULL};
    expect_error(a5, NULL, "needs a value");
    char *a6[] = {"lugred", "--log-level", "loud", NULL};
    expect_error(a6, NULL, "--log-level");
    char *a7[] = {"lugred", "--fault-drop-replies", "1.5", NULL};
    expect_error(a7, NULL, "out of range");
    char *a8[] = {"lugred", "stray", NULL};
    expect_error(a8, NULL, "expected an option");
    char *a9[] = {"lugred", "--max-sessions", "nan", NULL};
    expect_error(a9, NULL, "not a number");
    char *a10[] = {"lugred", "--help=yes", NULL};
    expect_error(a10, NULL, "takes no value");
    char *a11[] = {"lugred", "--rpc", "", NULL};
    expect_error(a11, NULL, "--rpc");
    /* a bad environment variable is named as such */
    char *argv[] = {"lugred", NULL};
    char *envp[] = {"LUGRED_MAX_STEPS_PER_REQUEST=-3", NULL};
    expect_error(argv, envp, "LUGRED_MAX_STEPS_PER_REQUEST");
}

/* The whole message, not a part of it: lugred words "did you mean" as lugre does. */
static void expect_exact(char **argv, char **envp, const char *want)
{
    lugre_server_config c;
    lugri_config_action act;
    char err[ERRLEN] = "";
    assert_int_equal(parse(&c, argv, envp, &act, err), LUGRE_EINVAL);
    assert_string_equal(err, want);
}

/* A misspelt option or log level gets the nearest one, as every lugre command does
 * (common/opt.c); a word near nothing gets none; the build's hidden actions are never offered. */
static void test_did_you_mean(void **state)
{
    (void)state;
    char *a1[] = {"lugred", "--rcp", "tcp://127.0.0.1:*", NULL};
    expect_exact(a1, NULL, "unknown option '--rcp'; did you mean '--rpc'? (see 'lugred --help')");
    char *a2[] = {"lugred", "--max-sesions=5", NULL};
    expect_exact(a2, NULL,
                 "unknown option '--max-sesions'; did you mean '--max-sessions'? (see 'lugred "
                 "--help')");
    char *a3[] = {"lugred", "--zzzzzz", NULL};
    expect_exact(a3, NULL, "unknown option '--zzzzzz' (see 'lugred --help')");
    char *a4[] = {"lugred", "--help-mam", NULL};
    expect_exact(a4, NULL, "unknown option '--help-mam' (see 'lugred --help')");
    char *a5[] = {"lugred", "--log-level", "debgu", NULL};
    expect_exact(a5, NULL,
                 "--log-level debgu: want error, warn, info or debug; did you mean "
                 "'debug'?");
    char *a6[] = {"lugred", "--log-level=loud", NULL};
    expect_exact(a6, NULL, "--log-level loud: want error, warn, info or debug");
    char *argv[] = {"lugred", NULL};
    char *envp[] = {"LUGRED_LOG_LEVEL=wran", NULL};
    expect_exact(argv, envp,
                 "--log-level wran: want error, warn, info or debug; did you mean 'warn'? (from "
                 "LUGRED_LOG_LEVEL)");
}

static void test_relations(void **state)
{
    (void)state;
    char *a1[] = {"lugred", "--batch-samples", "5000", "--max-samples-per-batch", "4096", NULL};
    expect_error(a1, NULL, "--batch-samples");
    char *a2[] = {"lugred", "--ring-capacity", "100", "--max-ring-capacity", "50", NULL};
    expect_error(a2, NULL, "--ring-capacity");
    char *a3[] = {"lugred", "--rpc", "tcp://127.0.0.1:7", "--pub", "tcp://127.0.0.1:7", NULL};
    expect_error(a3, NULL, "differ");
    /* two wildcard ports are two different ports */
    lugre_server_config c;
    lugri_config_action act;
    char err[ERRLEN];
    char *ok[] = {"lugred", "--rpc", "tcp://127.0.0.1:*", "--pub", "tcp://127.0.0.1:*", NULL};
    assert_int_equal(parse(&c, ok, NULL, &act, err), LUGRE_OK);
    /* a config built in code is held to the table's bounds too */
    lugre_server_config_default(&c);
    c.max_steps_per_request = 0;
    assert_int_equal(lugri_config_validate(&c, err, sizeof err), LUGRE_EINVAL);
    lugre_server_config_default(&c);
    c.log_level = (lugre_log_level)9;
    assert_int_equal(lugri_config_validate(&c, err, sizeof err), LUGRE_EINVAL);
}

/* --spin-us: off by default, from the environment or a flag, bounded to a millisecond. */
static void test_spin_us(void **state)
{
    (void)state;
    lugre_server_config c;
    lugri_config_action act;
    char err[ERRLEN];
    lugre_server_config_default(&c);
    assert_int_equal(c.spin_us, 0);
    char *argv[] = {"lugred", NULL};
    char *envp[] = {"LUGRED_SPIN_US=50", NULL};
    assert_int_equal(parse(&c, argv, envp, &act, err), LUGRE_OK);
    assert_int_equal(c.spin_us, 50);
    char *a1[] = {"lugred", "--spin-us", "1000", NULL};
    assert_int_equal(parse(&c, a1, envp, &act, err), LUGRE_OK);
    assert_int_equal(c.spin_us, 1000);
    char *a2[] = {"lugred", "--spin-us", "1001", NULL};
    expect_error(a2, NULL, "out of range");
    char *a3[] = {"lugred", "--spin-us", "-1", NULL};
    expect_error(a3, NULL, "--spin-us");
    lugre_server_config_default(&c);
    c.spin_us = 5000; /* embedding: held to the same bound */
    assert_int_equal(lugri_config_validate(&c, err, sizeof err), LUGRE_EINVAL);
}

static void test_actions(void **state)
{
    (void)state;
    lugre_server_config c;
    lugri_config_action act;
    char err[ERRLEN];
    char *a1[] = {"lugred", "--help", NULL};
    assert_int_equal(parse(&c, a1, NULL, &act, err), LUGRE_OK);
    assert_int_equal(act, LUGRI_CONFIG_HELP);
    char *a2[] = {"lugred", "--version", NULL};
    assert_int_equal(parse(&c, a2, NULL, &act, err), LUGRE_OK);
    assert_int_equal(act, LUGRI_CONFIG_VERSION);
    char *a3[] = {"lugred", "--help-params", NULL};
    assert_int_equal(parse(&c, a3, NULL, &act, err), LUGRE_OK);
    assert_int_equal(act, LUGRI_CONFIG_HELP_PARAMS);
}

static void test_help_from_table(void **state)
{
    (void)state;
    int n = lugri_config_help(NULL, 0, "lugred");
    assert_true(n > 0);
    char *buf = malloc((size_t)n + 1);
    assert_int_equal(lugri_config_help(buf, (size_t)n + 1, "lugred"), n);
    assert_int_equal((int)strlen(buf), n);
    size_t count;
    const opt_row *o = lugri_options(&count);
    const char *test_section = strstr(buf, "Test-only options");
    assert_non_null(test_section);
    for (size_t i = 0; i < count; i++) {
        if (o[i].type == OPT_HEADING)
            continue;
        assert_non_null(lugri_option_find(o[i].name));
        if (o[i].flags & OPT_HIDDEN) /* --help-man, --help-completion: for the build */
            continue;
        char flag[80];
        snprintf(flag, sizeof flag, "--%s", o[i].name);
        const char *at = strstr(buf, flag);
        assert_non_null(at);
        /* test-only options are listed apart, after the heading */
        assert_true(lugri_option_test_only(&o[i]) ? at > test_section : at < test_section);
        if (o[i].env)
            assert_non_null(strstr(buf, o[i].env));
        if (o[i].def && o[i].kind != LUGRI_OPT_STR)
            assert_non_null(strstr(buf, o[i].def));
        assert_non_null(lugri_option_find(o[i].name));
    }
    for (const char *line = buf; *line;) {
        const char *nl = strchr(line, '\n');
        assert_non_null(nl);
        assert_true(nl - line <= 100); /* fits a terminal */
        line = nl + 1;
    }
    /* a short buffer is truncated, not overrun, and still says how much it needed */
    char small[16];
    assert_int_equal(lugri_config_help(small, sizeof small, "lugred"), n);
    assert_int_equal(strlen(small), sizeof small - 1);
    free(buf);
    assert_null(lugri_option_find("nope"));
}

/* The man page and the bash completion come from the same rows as --help (--help-man,
 * --help-completion, as every other program's): every production option in both, the
 * test-only ones in a section of their own and never completed, the log levels completed. */
static char *s_capture(int man)
{
    char *text = NULL;
    size_t n = 0;
    FILE *f = open_memstream(&text, &n);
    assert_non_null(f);
    if (man)
        lugri_config_man(f, "9.9.9");
    else
        lugri_config_completion(f);
    assert_int_equal(fclose(f), 0);
    return text;
}

static void test_man_and_completion(void **state)
{
    (void)state;
    char *man = s_capture(1), *comp = s_capture(0);
    assert_non_null(strstr(man, ".TH LUGRED 8"));
    assert_non_null(strstr(man, "9.9.9"));
    const char *test_section = strstr(man, ".SH TEST\\-ONLY OPTIONS");
    assert_non_null(test_section);
    size_t count;
    const opt_row *o = lugri_options(&count);
    for (size_t i = 0; i < count; i++) {
        if (o[i].type == OPT_HEADING || (o[i].flags & OPT_HIDDEN))
            continue;
        char roff[96], word[96];
        size_t k = (size_t)snprintf(roff, sizeof roff, "\\fB");
        for (const char *p = "--"; *p; p++)
            k += (size_t)snprintf(roff + k, sizeof roff - k, "\\-");
        for (const char *p = o[i].name; *p; p++)
            k += (size_t)snprintf(roff + k, sizeof roff - k, *p == '-' ? "\\-" : "%c", *p);
        snprintf(roff + k, sizeof roff - k, "\\fR");
        const char *at = strstr(man, roff);
        if (!at) {
            print_error("lugred.8 lacks %s\n", roff);
            fail();
        }
        int test_only = lugri_option_test_only(&o[i]);
        assert_true(test_only ? at > test_section : at < test_section);
        snprintf(word, sizeof word, " --%s ", o[i].name);
        char *line = strstr(comp, "opts=\"");
        assert_non_null(line);
        char opts[4096];
        snprintf(opts, sizeof opts, " %.*s ", (int)strcspn(line + 6, "\""), line + 6);
        assert_true(test_only ? !strstr(opts, word) : strstr(opts, word) != NULL);
    }
    assert_null(strstr(man, "help\\-man")); /* the build's own actions stay hidden */
    assert_non_null(strstr(comp, "--log-level) COMPREPLY=($(compgen -W \"error warn info debug\""));
    free(man);
    free(comp);
    /* the actions that print them */
    lugre_server_config c;
    lugri_config_action act;
    char err[ERRLEN];
    char *a1[] = {"lugred", "--help-man", NULL};
    assert_int_equal(parse(&c, a1, NULL, &act, err), LUGRE_OK);
    assert_int_equal(act, LUGRI_CONFIG_HELP_MAN);
    char *a2[] = {"lugred", "--help-completion", NULL};
    assert_int_equal(parse(&c, a2, NULL, &act, err), LUGRE_OK);
    assert_int_equal(act, LUGRI_CONFIG_HELP_COMPLETION);
    /* --help keeps the defaults and closed ranges of the numbers */
    char help[16384];
    lugri_config_help(help, sizeof help, "lugred");
    size_t k = 0; /* the words as one line: the wrapping does not matter */
    for (size_t i = 0; help[i]; i++)
        if (help[i] != ' ' && help[i] != '\n')
            help[k++] = help[i];
        else if (k && help[k - 1] != ' ')
            help[k++] = ' ';
    help[k] = '\0';
    assert_non_null(strstr(help, "(default 100000, range [1, 10000000])"));
    assert_non_null(strstr(help, "(default 5, range [0.05, 1000])"));
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_defaults),     cmocka_unit_test(test_env_then_flags),
        cmocka_unit_test(test_bad_values),   cmocka_unit_test(test_relations),
        cmocka_unit_test(test_actions),      cmocka_unit_test(test_help_from_table),
        cmocka_unit_test(test_spin_us),      cmocka_unit_test(test_man_and_completion),
        cmocka_unit_test(test_did_you_mean),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}

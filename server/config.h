/* config.h: the daemon's options, as rows of the one option parser (common/opt.h) over
 * lugri_daemon_config. One table (name, kind, default, bounds, environment variable, help)
 * drives lugre_server_config_default(), flag and environment parsing, validation, --help, the
 * man page and the bash completion, so an option is added in one place. */
#ifndef LUGRI_SERVER_CONFIG_H
#define LUGRI_SERVER_CONFIG_H

#include <stddef.h>
#include <stdio.h>

#include "fault.h"
#include "lugre/server.h"
#include "opt.h"

/* A row's .kind: how its value is read and stored at its .offset. */
typedef enum lugri_opt_type {
    LUGRI_OPT_STR = 0,    /* char[] member: an endpoint, a path */
    LUGRI_OPT_U32 = 1,    /* uint32_t member */
    LUGRI_OPT_F64 = 2,    /* double member */
    LUGRI_OPT_LEVEL = 3,  /* lugre_log_level member, by name */
    LUGRI_OPT_ACTION = 4, /* --help, --help-params, --version, ...: no member, no value */
    LUGRI_OPT_FLAG = 5,   /* int member: 1 when given without a value; env 1/0, true/false */
    LUGRI_OPT_SIZE = 6    /* uint64_t member: bytes, or with a K/M/G suffix; "auto": UINT64_MAX */
} lugri_opt_type;

/* What the command line asks for besides running. */
typedef enum lugri_config_action {
    LUGRI_CONFIG_RUN = 0,
    LUGRI_CONFIG_HELP = 1,
    LUGRI_CONFIG_HELP_PARAMS = 2,
    LUGRI_CONFIG_VERSION = 3,
    LUGRI_CONFIG_HELP_MAN = 4,       /* the build's man page (cmake/docs.cmake) */
    LUGRI_CONFIG_HELP_COMPLETION = 5 /* and bash completion */
} lugri_config_action;

/* What lugred's command line sets: the embeddable server's configuration and the test-only
 * faults, which are not part of the public configuration (fault.h). */
typedef struct lugri_daemon_config {
    lugre_server_config server;
    lugri_fault_config fault;
} lugri_daemon_config;

/* The rows (count: without the end row; the test-only ones after an OPT_HEADING row). */
const opt_row *lugri_options(size_t *count);
const opt_row *lugri_option_find(const char *name);
/* 1 for a test-only row (fault injection: listed apart, never for production). */
int lugri_option_test_only(const opt_row *o);

/* Sets one option from text, checking kind and bounds. */
int lugri_option_set(lugri_daemon_config *c, const opt_row *o, const char *text, char *err,
                     size_t errlen);

/* Defaults, then the environment (envp: NULL-terminated "NAME=value" strings, may be NULL),
 * then the flags ("--name value" or "--name=value"), then lugri_config_validate().
 * LUGRE_EINVAL with err naming the option and the rule. */
int lugri_config_parse(lugri_daemon_config *c, int argc, char *const *argv, char *const *envp,
                       lugri_config_action *action, char *err, size_t errlen);

/* Relations between options (batch <= max batch, ring <= max ring, endpoints set). */
int lugri_config_validate(const lugre_server_config *c, char *err, size_t errlen);

/* The --help text (opt_help of the rows); returns the length it needed, like snprintf. */
int lugri_config_help(char *buf, size_t len, const char *prog);
/* lugred.8 (roff) and lugred's bash completion from the same rows (--help-man,
 * --help-completion; cmake/docs.cmake). */
void lugri_config_man(FILE *f, const char *version);
void lugri_config_completion(FILE *f);

#endif

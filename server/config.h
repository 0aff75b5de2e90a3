/* config.h: the daemon's option table. One table (name, type, default, bounds, environment
 * variable, doc) drives lugre_server_config_default(), flag and environment parsing,
 * validation and the --help text, so an option is added in one place. */
#ifndef LUGRI_SERVER_CONFIG_H
#define LUGRI_SERVER_CONFIG_H

#include <stddef.h>

#include "fault.h"
#include "lugre/server.h"

typedef enum lugri_opt_type {
    LUGRI_OPT_STR = 0,    /* char[] member: an endpoint, a path */
    LUGRI_OPT_U32 = 1,    /* uint32_t member */
    LUGRI_OPT_F64 = 2,    /* double member */
    LUGRI_OPT_LEVEL = 3,  /* lugre_log_level member, by name */
    LUGRI_OPT_ACTION = 4, /* --help, --help-params, --version: no member, no value */
    LUGRI_OPT_FLAG = 5,   /* int member: 1 when given without a value; env 1/0, true/false */
    LUGRI_OPT_SIZE = 6    /* uint64_t member: bytes, or with a K/M/G suffix; "auto": UINT64_MAX */
} lugri_opt_type;

typedef struct lugri_option {
    const char *name; /* the flag without "--" */
    lugri_opt_type type;
    size_t offset;   /* into lugri_daemon_config */
    size_t size;     /* of the member (STR: buffer size) */
    const char *def; /* default, as text: one parser reads defaults, env and flags */
    double min, max; /* closed bounds of numeric options */
    const char *env; /* environment variable, NULL: none */
    const char *metavar;
    const char *doc;
    int test_only; /* 1: fault injection, listed apart and never for production */
} lugri_option;

/* What the command line asks for besides running. */
typedef enum lugri_config_action {
    LUGRI_CONFIG_RUN = 0,
    LUGRI_CONFIG_HELP = 1,
    LUGRI_CONFIG_HELP_PARAMS = 2,
    LUGRI_CONFIG_VERSION = 3
} lugri_config_action;

/* What lugred's command line sets: the embeddable server's configuration and the test-only
 * faults, which are not part of the public configuration (fault.h). */
typedef struct lugri_daemon_config {
    lugre_server_config server;
    lugri_fault_config fault;
} lugri_daemon_config;

const lugri_option *lugri_options(size_t *count);
const lugri_option *lugri_option_find(const char *name);

/* Sets one option from text, checking type and bounds. */
int lugri_option_set(lugri_daemon_config *c, const lugri_option *o, const char *text, char *err,
                     size_t errlen);

/* Defaults, then the environment (envp: NULL-terminated "NAME=value" strings, may be NULL),
 * then the flags ("--name value" or "--name=value"), then lugri_config_validate().
 * LUGRE_EINVAL with err naming the option and the rule. */
int lugri_config_parse(lugri_daemon_config *c, int argc, char *const *argv, char *const *envp,
                       lugri_config_action *action, char *err, size_t errlen);

/* Relations between options (batch <= max batch, ring <= max ring, endpoints set). */
int lugri_config_validate(const lugre_server_config *c, char *err, size_t errlen);

/* The --help text; returns the length it needed, like snprintf. */
int lugri_config_help(char *buf, size_t len, const char *prog);

#endif

/* config.h: the daemon's option table. One table (name, type, default, bounds, environment
 * variable, doc) drives lugre_server_config_default(), flag and environment parsing,
 * validation and the --help text, so an option is added in one place. */
#ifndef LUGRE_SERVER_CONFIG_H
#define LUGRE_SERVER_CONFIG_H

#include <stddef.h>

#include "fault.h"
#include "lugre/server.h"

typedef enum lugre_opt_type {
    LUGRE_OPT_STR = 0,    /* char[] member: an endpoint, a path */
    LUGRE_OPT_U32 = 1,    /* uint32_t member */
    LUGRE_OPT_F64 = 2,    /* double member */
    LUGRE_OPT_LEVEL = 3,  /* lugre_log_level member, by name */
    LUGRE_OPT_ACTION = 4, /* --help, --help-params, --version: no member, no value */
    LUGRE_OPT_FLAG = 5    /* int member: 1 when given without a value; env 1/0, true/false */
} lugre_opt_type;

typedef struct lugre_option {
    const char *name; /* the flag without "--" */
    lugre_opt_type type;
    size_t offset;   /* into lugre_daemon_config */
    size_t size;     /* of the member (STR: buffer size) */
    const char *def; /* default, as text: one parser reads defaults, env and flags */
    double min, max; /* closed bounds of numeric options */
    const char *env; /* environment variable, NULL: none */
    const char *metavar;
    const char *doc;
    int test_only; /* 1: fault injection, listed apart and never for production */
} lugre_option;

/* What the command line asks for besides running. */
typedef enum lugre_config_action {
    LUGRE_CONFIG_RUN = 0,
    LUGRE_CONFIG_HELP = 1,
    LUGRE_CONFIG_HELP_PARAMS = 2,
    LUGRE_CONFIG_VERSION = 3
} lugre_config_action;

/* What lugred's command line sets: the embeddable server's configuration and the test-only
 * faults, which are not part of the public configuration (fault.h). */
typedef struct lugre_daemon_config {
    lugre_server_config server;
    lugre_fault_config fault;
} lugre_daemon_config;

const lugre_option *lugre_options(size_t *count);
const lugre_option *lugre_option_find(const char *name);

/* Sets one option from text, checking type and bounds. */
int lugre_option_set(lugre_daemon_config *c, const lugre_option *o, const char *text, char *err,
                     size_t errlen);

/* Defaults, then the environment (envp: NULL-terminated "NAME=value" strings, may be NULL),
 * then the flags ("--name value" or "--name=value"), then lugre_config_validate().
 * LUGRE_EINVAL with err naming the option and the rule. */
int lugre_config_parse(lugre_daemon_config *c, int argc, char *const *argv, char *const *envp,
                       lugre_config_action *action, char *err, size_t errlen);

/* Relations between options (batch <= max batch, ring <= max ring, endpoints set). */
int lugre_config_validate(const lugre_server_config *c, char *err, size_t errlen);

/* The --help text; returns the length it needed, like snprintf. */
int lugre_config_help(char *buf, size_t len, const char *prog);

#endif

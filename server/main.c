/* main.c: lugred, a thin main around the server library: options (flags, environment),
 * signals, the readiness line on stdout.
 *
 * Global state: s_server is the one static the signal handlers touch; they only call
 * lugre_server_stop() (SIGINT, SIGTERM) or lugre_server_reload_keys() (SIGHUP), each an
 * atomic store of a flag the loop reads (async-signal-safe). */
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "config.h"
#include "fd_limit.h"
#include "lugre/server.h"
#include "persist.h"
#include "sd_ready.h"
#include "lugre/sim.h"
#include "service.h"

extern char **environ;

static lugre_server *volatile s_server;

static void s_on_signal(int sig)
{
    lugre_server *s = s_server;
    if (s && sig == SIGHUP)
        lugre_server_reload_keys(s); /* the loop rereads the allowlist at its next turn */
    else if (s)
        lugre_server_stop(s);
}

static int s_print_help(int params)
{
    int n = params ? lugre_fields_help(NULL, 0) : lugri_config_help(NULL, 0, "lugred");
    char *buf = n > 0 ? malloc((size_t)n + 1) : NULL;
    if (!buf)
        return 1;
    if (params)
        lugre_fields_help(buf, (size_t)n + 1);
    else
        lugri_config_help(buf, (size_t)n + 1, "lugred");
    if (params)
        fputs("Model parameters (Create/Configure params, `name=value`):\n", stdout);
    fputs(buf, stdout);
    free(buf);
    return 0;
}

int main(int argc, char **argv)
{
    lugri_daemon_config d;
    lugri_config_action action;
    char err[512];
    if (lugri_config_parse(&d, argc, argv, environ, &action, err, sizeof err) != LUGRE_OK) {
        fprintf(stderr, "lugred: %s\n", err);
        return 2;
    }
    if (action == LUGRI_CONFIG_HELP || action == LUGRI_CONFIG_HELP_PARAMS)
        return s_print_help(action == LUGRI_CONFIG_HELP_PARAMS);
    if (action == LUGRI_CONFIG_HELP_MAN || action == LUGRI_CONFIG_HELP_COMPLETION) {
        if (action == LUGRI_CONFIG_HELP_MAN)
            lugri_config_man(stdout, LUGRI_SERVER_VERSION);
        else
            lugri_config_completion(stdout);
        return fflush(stdout) == 0 ? 0 : 1;
    }
    if (action == LUGRI_CONFIG_VERSION) {
        printf("lugred %s (lugre.v%u.%u)\n", LUGRI_SERVER_VERSION, LUGRI_WIRE_MAJOR,
               LUGRI_WIRE_MINOR);
        return 0;
    }
    /* a state dir it cannot write is a wrong setting, said before anything starts */
    if (d.server.state_dir[0] &&
        lugri_persist_check_dir(d.server.state_dir, err, sizeof err) != LUGRE_OK) {
        fprintf(stderr, "lugred: %s\n", err);
        return 2;
    }
    /* every connection costs a descriptor before its handshake: as many as allowed */
    lugri_fd_limit fdl;
    lugri_log boot = {.level = d.server.log_level};
    if (lugri_fd_limit_raise(&fdl) == 0)
        lugri_fd_limit_log(&fdl, &boot);
    lugre_server *srv = NULL;
    if (lugre_server_new(&srv, &d.server, NULL, err, sizeof err) != LUGRE_OK) {
        fprintf(stderr, "lugred: %s\n", err);
        return 1;
    }
    if (lugri_server_set_faults(srv, &d.fault) != LUGRE_OK) { /* TEST ONLY options */
        fprintf(stderr, "lugred: out of memory\n");
        lugre_server_destroy(&srv);
        return 1;
    }
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = s_on_signal; /* no SA_RESTART: zmq_poll returns at once with EINTR */
    sigemptyset(&sa.sa_mask);
    s_server = srv;
    sigaction(SIGINT, &sa, NULL);
    sigaction(SIGTERM, &sa, NULL);
    sigaction(SIGHUP, &sa, NULL);
    signal(SIGPIPE, SIG_IGN);
    printf("rpc=%s pub=%s\n", lugre_server_rpc_endpoint(srv), lugre_server_pub_endpoint(srv));
    fflush(stdout);
    lugri_sd_ready(lugre_server_rpc_endpoint(srv), lugre_server_pub_endpoint(srv)); /* systemd */
    int rc = lugre_server_run(srv);
    /* no handler may see the pointer while the server goes away */
    sigset_t block;
    sigemptyset(&block);
    sigaddset(&block, SIGINT);
    sigaddset(&block, SIGTERM);
    sigaddset(&block, SIGHUP);
    sigprocmask(SIG_BLOCK, &block, NULL);
    s_server = NULL;
    /* exit 1 when the state dir does not hold every session's latest state: a supervisor
     * (systemd, k8s) then knows that the restart will not bring everything back */
    int saved = lugre_server_save_state(srv);
    lugre_server_destroy(&srv);
    return rc == LUGRE_OK && saved == LUGRE_OK ? 0 : 1;
}

/* cli_interrupt.c: SIGINT and SIGTERM as a request to stop, for the commands that create
 * things (simulate, sweep): they finish the request in flight, destroy what they created,
 * keep or remove their files whole, say "interrupted" and exit 128 + the signal. */
#include <signal.h>
#include <string.h>

#include "cli.h"

/* The one static: what the signal handler may touch. */
static volatile sig_atomic_t s_signal;

static void s_on_signal(int sig)
{
    s_signal = sig;
}

void cli_interrupt_on(void)
{
    struct sigaction sa;
    memset(&sa, 0, sizeof sa);
    sa.sa_handler = s_on_signal; /* no SA_RESTART: a wait returns, the request is resent */
    sigemptyset(&sa.sa_mask);
    sigaction(SIGINT, &sa, NULL);
    sigaction(SIGTERM, &sa, NULL);
}

int cli_interrupted(void)
{
    return s_signal;
}

int cli_interrupt_exit(void)
{
    return s_signal ? 128 + s_signal : CLI_EXIT_FAIL;
}

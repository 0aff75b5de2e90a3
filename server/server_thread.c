/* server_thread.c: lugre_server made and served in a thread of the embedding process (see
 * lugre/server.h). The thread makes the server itself, so that realtime_priority, applied by
 * lugre_server_new() to the calling thread, lands on the thread that runs the loop; start
 * waits on a condition variable until the binds have succeeded or failed. */
#include <pthread.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>

#include "lugre/server.h"

struct lugre_server_thread {
    lugre_server_config cfg;
    void *ctx;
    lugre_server *srv;
    pthread_t th;
    pthread_mutex_t mu;
    pthread_cond_t cv;
    int ready; /* under mu: lugre_server_new() has returned */
    int rc;    /* lugre_server_new()'s result, then lugre_server_run()'s */
    char err[512];
};

static void *s_main(void *arg)
{
    lugre_server_thread *t = arg;
    lugre_server *srv = NULL;
    int rc = lugre_server_new(&srv, &t->cfg, t->ctx, t->err, sizeof t->err);
    pthread_mutex_lock(&t->mu);
    t->srv = srv;
    t->rc = rc;
    t->ready = 1;
    pthread_cond_signal(&t->cv);
    pthread_mutex_unlock(&t->mu);
    if (rc == LUGRE_OK)
        t->rc = lugre_server_run(srv); /* read by stop after the join */
    return NULL;
}

/* What start made, unmade: the thread has been joined or never ran. */
static void s_free(lugre_server_thread *t)
{
    pthread_cond_destroy(&t->cv);
    pthread_mutex_destroy(&t->mu);
    free(t);
}

int lugre_server_thread_start(lugre_server_thread **out, const lugre_server_config *c,
                              void *zmq_ctx, char *err, size_t errlen)
{
    *out = NULL;
    lugre_server_thread *t = calloc(1, sizeof *t);
    if (!t) {
        snprintf(err, errlen, "out of memory");
        return LUGRE_ENOMEM;
    }
    t->cfg = *c;
    t->ctx = zmq_ctx;
    pthread_mutex_init(&t->mu, NULL);
    pthread_cond_init(&t->cv, NULL);
    /* the thread inherits the mask: every signal blocked from its first instruction on */
    sigset_t all, old;
    sigfillset(&all);
    pthread_sigmask(SIG_SETMASK, &all, &old);
    int prc = pthread_create(&t->th, NULL, s_main, t);
    pthread_sigmask(SIG_SETMASK, &old, NULL);
    if (prc != 0) {
        snprintf(err, errlen, "cannot start the server thread");
        s_free(t);
        return LUGRE_EIO;
    }
    pthread_mutex_lock(&t->mu);
    while (!t->ready)
        pthread_cond_wait(&t->cv, &t->mu);
    pthread_mutex_unlock(&t->mu);
    if (t->rc != LUGRE_OK) {
        int rc = t->rc;
        pthread_join(t->th, NULL);
        snprintf(err, errlen, "%s", t->err);
        s_free(t);
        return rc;
    }
    *out = t;
    return LUGRE_OK;
}

int lugre_server_thread_stop(lugre_server_thread **tp)
{
    if (!tp || !*tp)
        return LUGRE_OK;
    lugre_server_thread *t = *tp;
    lugre_server_stop(t->srv);
    pthread_join(t->th, NULL);
    int rc = t->rc;
    lugre_server_destroy(&t->srv);
    s_free(t);
    *tp = NULL;
    return rc;
}

const char *lugre_server_thread_rpc_endpoint(const lugre_server_thread *t)
{
    return lugre_server_rpc_endpoint(t->srv);
}

const char *lugre_server_thread_pub_endpoint(const lugre_server_thread *t)
{
    return lugre_server_pub_endpoint(t->srv);
}

const char *lugre_server_thread_rpc_extra_endpoint(const lugre_server_thread *t)
{
    return lugre_server_rpc_extra_endpoint(t->srv);
}

const char *lugre_server_thread_pub_extra_endpoint(const lugre_server_thread *t)
{
    return lugre_server_pub_extra_endpoint(t->srv);
}

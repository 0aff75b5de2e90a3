/* controller.c: a controller written outside the lugred tree, against the installed client
 * library only (lugre/client.h). It holds the pulling end still (vp = 0) and drives the
 * capsule to a target position with the external force u, one lockstep Step per decision:
 * a PD law that also cancels the spring's pull (m v' = k l - F + u), u = kp (target - x) -
 * kd v - k l. Friction stops it where |kp e| < Fs, so kp sets the final error (5.88 N / 200
 * N/m: about 3 cm).
 *
 *   controller [--server EP] [--target X] [--steps N]     (EP default: $LUGRE_SERVER, else
 *                                                          tcp://127.0.0.1:5555)
 * Prints the final position and exits 0 when it is within Fs / kp of the target. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <lugre/client.h>

static int s_usage(const char *prog, int status)
{
    fprintf(status ? stderr : stdout,
            "usage: %s [--server EP] [--target X] [--steps N]\n"
            "Drives a lugred session to position X [m] by the external force u (lockstep).\n",
            prog);
    return status;
}

int main(int argc, char **argv)
{
    const char *ep = getenv("LUGRE_SERVER");
    double target = 1.0;
    long steps = 2000;
    for (int i = 1; i < argc; i++) {
        if (!strcmp(argv[i], "-h") || !strcmp(argv[i], "--help"))
            return s_usage(argv[0], 0);
        if (i + 1 >= argc)
            return s_usage(argv[0], 2);
        if (!strcmp(argv[i], "--server"))
            ep = argv[++i];
        else if (!strcmp(argv[i], "--target"))
            target = atof(argv[++i]);
        else if (!strcmp(argv[i], "--steps"))
            steps = atol(argv[++i]);
        else
            return s_usage(argv[0], 2);
    }
    if (!ep || !*ep)
        ep = "tcp://127.0.0.1:5555";

    lugre_client *c = NULL;
    lugre_client_opts o;
    lugre_client_opts_default(&o);
    o.timeout_ms = 2000;
    o.name = "outside-controller";
    if (lugre_client_new(&c, ep, &o) != LUGRE_OK || lugre_client_hello(c, NULL) != LUGRE_OK) {
        fprintf(stderr, "controller: no lugred answers at %s: %s\n", ep,
                c ? lugre_client_last_error(c)->message : "cannot create a client");
        lugre_client_destroy(&c);
        return 1;
    }
    lugre_create_opts co;
    lugre_create_opts_init(&co);
    const char *set[] = {"vp=0"};
    co.preset = "paper-fig4";
    co.set = set;
    co.n_set = 1;
    co.label = "outside-controller";
    lugre_session_info s;
    if (lugre_client_create(c, &co, &s) != LUGRE_OK) {
        fprintf(stderr, "controller: create: %s\n", lugre_client_last_error(c)->message);
        lugre_client_destroy(&c);
        return 1;
    }
    lugre_step_result r;
    memset(&r, 0, sizeof r);
    double x = 0.0;
    int rc = 0;
    for (long k = 0; k < steps; k++) {
        const double kp = 200.0, kd = 28.0, k_spring = 2.0; /* k: paper-fig4's spring [N/m] */
        lugre_inputs in = {.vp = 0.0,
                           .u = kp * (target - x) - kd * r.state.v - k_spring * r.state.l};
        if (lugre_client_step(c, s.id, (uint64_t)k, 1, &in, &r) != LUGRE_OK) {
            fprintf(stderr, "controller: step %ld: %s\n", k, lugre_client_last_error(c)->message);
            rc = 1;
            break;
        }
        x = r.state.x;
    }
    printf("session %u: t = %.3f s, x = %.4f m (target %.4f m)\n", s.id, r.t, x, target);
    if (rc == 0 && fabs(x - target) > 5.88 / 200.0) /* Fs / kp of paper-fig4, about 3 cm */
        rc = 1;
    lugre_client_destroy_session(c, s.id);
    lugre_client_destroy(&c);
    return rc;
}

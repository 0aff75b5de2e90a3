/* sd_ready.c: the readiness notification of lugred.service (Type=notify), through libsystemd's
 * sd_notify when the build has it (server/CMakeLists.txt defines LUGRI_HAVE_SYSTEMD). */
#include "sd_ready.h"

#include <stdio.h>

#ifdef LUGRI_HAVE_SYSTEMD
#include <systemd/sd-daemon.h>
#endif

int lugri_sd_ready(const char *rpc_endpoint, const char *pub_endpoint)
{
#ifdef LUGRI_HAVE_SYSTEMD
    char msg[640];
    snprintf(msg, sizeof msg, "READY=1\nSTATUS=requests on %s, stream on %s", rpc_endpoint,
             pub_endpoint);
    int rc = sd_notify(0, msg);
    return rc > 0 ? 1 : rc == 0 ? 0 : -1;
#else
    (void)rpc_endpoint;
    (void)pub_endpoint;
    return 0;
#endif
}

/* sd_ready.h: tells systemd (Type=notify) that lugred is ready, once both sockets are bound. */
#ifndef LUGRI_SD_READY_H
#define LUGRI_SD_READY_H

/* READY=1 with the bound endpoints as STATUS= to $NOTIFY_SOCKET; nothing without it, or in a
 * build without libsystemd. Returns 1 if sent, 0 if there was nowhere to send, -1 on error. */
int lugri_sd_ready(const char *rpc_endpoint, const char *pub_endpoint);

#endif

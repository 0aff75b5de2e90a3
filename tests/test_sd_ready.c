/* test_sd_ready.c: lugred's readiness for systemd (server/sd_ready.c): READY=1 and the bound
 * endpoints reach the datagram socket $NOTIFY_SOCKET names, as systemd's would; without
 * $NOTIFY_SOCKET nothing is sent. A socket in a temporary folder stands in for systemd's. */
#include <poll.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <cmocka.h>

#include "sd_ready.h"

typedef struct s_listener {
    char dir[40];
    char path[64];
    int fd;
} s_listener;

static int s_setup(void **state)
{
    s_listener *l = calloc(1, sizeof *l);
    assert_non_null(l);
    snprintf(l->dir, sizeof l->dir, "/tmp/lugre-sd-ready.XXXXXX");
    assert_non_null(mkdtemp(l->dir));
    snprintf(l->path, sizeof l->path, "%s/notify", l->dir);
    l->fd = socket(AF_UNIX, SOCK_DGRAM, 0);
    assert_true(l->fd >= 0);
    struct sockaddr_un a = {.sun_family = AF_UNIX};
    snprintf(a.sun_path, sizeof a.sun_path, "%s", l->path);
    assert_int_equal(bind(l->fd, (struct sockaddr *)&a, sizeof a), 0);
    *state = l;
    return 0;
}

static int s_teardown(void **state)
{
    s_listener *l = *state;
    close(l->fd);
    unlink(l->path);
    rmdir(l->dir);
    unsetenv("NOTIFY_SOCKET");
    free(l);
    return 0;
}

static void test_ready_reaches_notify_socket(void **state)
{
    s_listener *l = *state;
    assert_int_equal(setenv("NOTIFY_SOCKET", l->path, 1), 0);
    int rc = lugri_sd_ready("tcp://127.0.0.1:5555", "tcp://127.0.0.1:5556");
#ifndef LUGRI_HAVE_SYSTEMD
    assert_int_equal(rc, 0); /* a build without libsystemd sends nothing */
    skip();
#endif
    assert_int_equal(rc, 1);
    struct pollfd p = {.fd = l->fd, .events = POLLIN};
    assert_int_equal(poll(&p, 1, 10000), 1); /* sent before the call returned: no race */
    char buf[1024];
    ssize_t n = recv(l->fd, buf, sizeof buf - 1, 0);
    assert_true(n > 0);
    buf[n] = '\0';
    assert_non_null(strstr(buf, "READY=1\n"));
    assert_non_null(
        strstr(buf, "STATUS=requests on tcp://127.0.0.1:5555, stream on tcp://127.0.0.1:5556"));
}

static void test_nothing_without_notify_socket(void **state)
{
    s_listener *l = *state;
    unsetenv("NOTIFY_SOCKET");
    assert_int_equal(lugri_sd_ready("tcp://127.0.0.1:5555", "tcp://127.0.0.1:5556"), 0);
    struct pollfd p = {.fd = l->fd, .events = POLLIN};
    assert_int_equal(poll(&p, 1, 0), 0);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test_setup_teardown(test_ready_reaches_notify_socket, s_setup, s_teardown),
        cmocka_unit_test_setup_teardown(test_nothing_without_notify_socket, s_setup, s_teardown),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}

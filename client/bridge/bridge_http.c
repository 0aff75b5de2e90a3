/* bridge_http.c: the HTTP side of the --listen port: the built page from the web root (GET
 * only, plain file names, no ".."), or a page that says it was not built (npm was missing
 * when the build was configured) and where the WebSocket protocol is. */
#include <stdio.h>
#include <string.h>
#include <sys/stat.h>

#include <libwebsockets.h>

#include "bridge_internal.h"

static const char *s_mime(const char *path)
{
    static const struct {
        const char *ext, *mime;
    } t[] = {{".html", "text/html; charset=utf-8"},
             {".js", "text/javascript; charset=utf-8"},
             {".css", "text/css; charset=utf-8"},
             {".json", "application/json"},
             {".png", "image/png"},
             {".svg", "image/svg+xml"},
             {".proto", "text/plain; charset=utf-8"},
             {".map", "application/json"}};
    const char *dot = strrchr(path, '.');
    for (size_t i = 0; dot && i < sizeof t / sizeof t[0]; i++)
        if (strcmp(dot, t[i].ext) == 0)
            return t[i].mime;
    return "application/octet-stream";
}

static int s_safe(const char *p)
{
    if (strstr(p, ".."))
        return 0;
    for (; *p; p++)
        if (!((*p >= 'a' && *p <= 'z') || (*p >= 'A' && *p <= 'Z') || (*p >= '0' && *p <= '9') ||
              *p == '.' || *p == '_' || *p == '-' || *p == '/'))
            return 0;
    return 1;
}

static int s_regular(const char *path)
{
    struct stat st;
    return stat(path, &st) == 0 && S_ISREG(st.st_mode);
}

static int s_not_built(struct lws *wsi)
{
    static const char body[] =
        "<!doctype html><html><head><meta charset=\"utf-8\"><title>lugre bridge</title></head>"
        "<body><h1>lugre bridge: page not built</h1><p>The web page was not built: npm was not "
        "found (or could not install the page's packages) when the project was configured. "
        "Install nodejs and npm (scripts/deps.sh) and build again.</p><p>The Foxglove WebSocket "
        "protocol is served on this port all the same: open Foxglove or Lichtblick and connect "
        "to ws://HOST:PORT of this page.</p></body></html>";
    unsigned char buf[LWS_PRE + 2048];
    unsigned char *start = buf + LWS_PRE, *p = start, *end = buf + sizeof buf;
    if (lws_add_http_common_headers(wsi, HTTP_STATUS_SERVICE_UNAVAILABLE,
                                    "text/html; charset=utf-8", sizeof body - 1, &p, end) ||
        lws_finalize_write_http_header(wsi, start, &p, end))
        return -1;
    memcpy(p = start, body, sizeof body - 1);
    if (lws_write(wsi, start, sizeof body - 1, LWS_WRITE_HTTP_FINAL) < 0)
        return -1;
    return lws_http_transaction_completed(wsi) ? -1 : 0;
}

int bridge_http_serve(struct lws *wsi, const char *web_root, const char *path)
{
    char file[1024];
    if (!path || path[0] != '/' || !s_safe(path))
        return lws_return_http_status(wsi, HTTP_STATUS_NOT_FOUND, NULL) ||
                       lws_http_transaction_completed(wsi)
                   ? -1
                   : 0;
    const char *name = strcmp(path, "/") == 0 ? "/index.html" : path;
    snprintf(file, sizeof file, "%s/index.html", web_root ? web_root : "");
    if (!web_root || !s_regular(file))
        return s_not_built(wsi);
    if ((size_t)snprintf(file, sizeof file, "%s%s", web_root, name) >= sizeof file ||
        !s_regular(file))
        return lws_return_http_status(wsi, HTTP_STATUS_NOT_FOUND, NULL) ||
                       lws_http_transaction_completed(wsi)
                   ? -1
                   : 0;
    int n = lws_serve_http_file(wsi, file, s_mime(file), NULL, 0);
    if (n < 0 || (n > 0 && lws_http_transaction_completed(wsi)))
        return -1;
    return 0;
}

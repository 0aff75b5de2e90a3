/* fmu_import.c: unpack, read the token, dlopen, look the functions up (see fmu_import.h). */
#include "fmu_import.h"

#include <dlfcn.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "support/fs.h"
#include "support/proc.h"

int fmu_unpack(const char *cmake_path, const char *fmu_path, char *dir, size_t dirlen)
{
    if (!fs_temp_dir(dir, dirlen, "lugre-fmu")) {
        fprintf(stderr, "fmu_unpack: no temporary directory\n");
        return -1;
    }
    char *argv[] = {(char *)cmake_path, "-E", "chdir", dir, (char *)cmake_path, "-E", "tar", "xf",
                    (char *)fmu_path,   NULL};
    proc_result r;
    if (proc_run(argv, &r, 120) != 0 || r.status != 0) {
        fprintf(stderr, "fmu_unpack: %s: status %d: %s\n", fmu_path, r.status, r.err ? r.err : "");
        proc_result_free(&r);
        return -1;
    }
    proc_result_free(&r);
    return 0;
}

int fmu_md_attr(const char *dir, const char *attr, char *buf, size_t len)
{
    char path[512], key[64];
    snprintf(path, sizeof path, "%s/modelDescription.xml", dir);
    snprintf(key, sizeof key, " %s=\"", attr);
    char *text = (char *)fs_read_file(path, NULL);
    const char *p = text ? strstr(text, key) : NULL;
    const char *end = p ? strchr(p + strlen(key), '"') : NULL;
    int rc = -1;
    if (end) {
        p += strlen(key);
        size_t n = (size_t)(end - p);
        if (n < len) {
            memcpy(buf, p, n);
            buf[n] = '\0';
            rc = 0;
        }
    }
    free(text);
    return rc;
}

static void *s_open(const char *dir, const char *platform)
{
    char so[512];
    snprintf(so, sizeof so, "%s/binaries/%s/lugre_capsule.so", dir, platform);
    void *dl = dlopen(so, RTLD_NOW | RTLD_LOCAL);
    if (!dl)
        fprintf(stderr, "dlopen %s: %s\n", so, dlerror());
    return dl;
}

int fmu3_open(fmu3 *f, const char *cmake_path, const char *fmu_path)
{
    memset(f, 0, sizeof *f);
    if (fmu_unpack(cmake_path, fmu_path, f->dir, sizeof f->dir) != 0)
        return -1;
    snprintf(f->resources, sizeof f->resources, "file://%s/resources/", f->dir);
    if (fmu_md_attr(f->dir, "instantiationToken", f->token, sizeof f->token) != 0) {
        fprintf(stderr, "fmu3_open: no instantiationToken in %s\n", fmu_path);
        return -1;
    }
    if (!(f->dl = s_open(f->dir, "x86_64-linux")))
        return -1;
#define X(n)                                                                                       \
    {                                                                                              \
        void *sym_ = dlsym(f->dl, "fmi3" #n);                                                      \
        if (!sym_) {                                                                               \
            fprintf(stderr, "fmu3_open: fmi3" #n " is not exported\n");                            \
            return -1;                                                                             \
        }                                                                                          \
        memcpy(&f->n, &sym_, sizeof sym_);                                                         \
    }
    FMU3_FUNCS(X)
#undef X
    return 0;
}

void fmu3_close(fmu3 *f)
{
    if (f->dl)
        dlclose(f->dl);
    if (f->dir[0])
        fs_rm_rf(f->dir);
    memset(f, 0, sizeof *f);
}

int fmu2_open(fmu2 *f, const char *cmake_path, const char *fmu_path)
{
    memset(f, 0, sizeof *f);
    if (fmu_unpack(cmake_path, fmu_path, f->dir, sizeof f->dir) != 0)
        return -1;
    if (fmu_md_attr(f->dir, "guid", f->token, sizeof f->token) != 0) {
        fprintf(stderr, "fmu2_open: no guid in %s\n", fmu_path);
        return -1;
    }
    if (!(f->dl = s_open(f->dir, "linux64")))
        return -1;
#define X(n)                                                                                       \
    {                                                                                              \
        void *sym_ = dlsym(f->dl, "fmi2" #n);                                                      \
        if (!sym_) {                                                                               \
            fprintf(stderr, "fmu2_open: fmi2" #n " is not exported\n");                            \
            return -1;                                                                             \
        }                                                                                          \
        memcpy(&f->n, &sym_, sizeof sym_);                                                         \
    }
    FMU2_FUNCS(X)
#undef X
    return 0;
}

void fmu2_close(fmu2 *f)
{
    if (f->dl)
        dlclose(f->dl);
    if (f->dir[0])
        fs_rm_rf(f->dir);
    memset(f, 0, sizeof *f);
}

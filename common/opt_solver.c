/* opt_solver.c: see opt_solver.h. */
#include <stdio.h>
#include <string.h>

#include "opt_solver.h"

const char *const opt_solver_methods[] = {"bdf", "dopri5", "dirk", "rk4", NULL};

_Static_assert(LUGRE_METHOD_BDF == 0 && LUGRE_METHOD_DOPRI5 == 1 && LUGRE_METHOD_DIRK == 2 &&
                   LUGRE_METHOD_RK4 == 3 && LUGRE_METHOD_COUNT == 4,
               "opt_solver_methods lists lugre_method in its order");

void opt_solver_to(const opt_solver *a, lugre_solver_opts *o)
{
    memset(o, 0, sizeof *o);
    o->method = (lugre_method)a->method;
    o->dt = a->dt;
    o->rtol = a->rtol;
    o->atol = a->atol;
    o->max_step = a->max_step;
    o->fixed_step = a->fixed_step;
    o->max_internal_steps = (long)a->max_internal_steps;
}

int opt_solver_flag(const char *field, char *out, size_t len)
{
    static const char prefix[] = "solver";
    size_t np = sizeof prefix - 1;
    if (!field || strncmp(field, prefix, np) != 0 || (field[np] != '\0' && field[np] != '.'))
        return -1;
    opt_solver dummy;
    opt_row rows[] = {OPT_SOLVER_ROWS(&dummy, NULL), OPT_ROW_END};
    if (field[np] == '\0') { /* the whole message: every option it may be about */
        size_t used = 0;
        out[0] = '\0';
        for (const opt_row *r = rows; r->name && used < len; r++)
            used += (size_t)snprintf(out + used, len - used, "%s--%s", used ? ", " : "", r->name);
        return 0;
    }
    /* the field's name with '-' for '_', up to a member of it */
    char name[64];
    const char *f = field + np + 1;
    size_t n = strcspn(f, ".");
    if (n == 0 || n >= sizeof name)
        return -1;
    for (size_t i = 0; i < n; i++)
        name[i] = f[i] == '_' ? '-' : f[i];
    name[n] = '\0';
    if (!opt_find(rows, name))
        return -1;
    snprintf(out, len, "--%s", name);
    return 0;
}

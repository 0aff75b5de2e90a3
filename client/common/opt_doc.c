/* opt_doc.c: documents generated from an option table: man page sections (roff) and the words
 * of a bash completion. The programs print them from a hidden --help-man/--help-completion
 * so that the build writes them from the very table the parser uses. */
#include <ctype.h>
#include <string.h>

#include "opt.h"

/* roff text: backslashes and dashes escaped, a leading dot or quote neutralised. */
static void s_roff(FILE *f, const char *s)
{
    if (*s == '.' || *s == '\'')
        fputs("\\&", f);
    for (; *s; s++) {
        if (*s == '\\')
            fputs("\\e", f);
        else if (*s == '-')
            fputs("\\-", f);
        else if (*s == '\n') {
            fputc('\n', f);
            if (s[1] == '.' || s[1] == '\'')
                fputs("\\&", f);
        } else
            fputc(*s, f);
    }
}

static void s_upper(FILE *f, const char *s)
{
    for (; *s; s++)
        fputc(*s == '-' ? '_' : toupper((unsigned char)*s), f);
}

void opt_man_header(FILE *f, const opt_man *m, const char *synopsis, const char *description)
{
    fputs(".TH ", f);
    s_upper(f, m->name);
    fprintf(f, " %d \"\" \"lugred %s\" \"%s\"\n", m->section, m->version ? m->version : "",
            m->section == 8 ? "System Administration" : "User Commands");
    fputs(".SH NAME\n", f);
    s_roff(f, m->name);
    fputs(" \\- ", f);
    s_roff(f, m->title);
    fputs("\n.SH SYNOPSIS\n.B ", f);
    s_roff(f, m->name);
    fputc('\n', f);
    s_roff(f, synopsis);
    fputs("\n.SH DESCRIPTION\n", f);
    s_roff(f, description);
    fputc('\n', f);
}

void opt_man_options(FILE *f, const char *title, const opt_row *rows)
{
    fputs(".SH ", f);
    s_roff(f, title);
    fputc('\n', f);
    for (const opt_row *o = rows; o && o->name; o++) {
        if (o->flags & OPT_HIDDEN)
            continue;
        if (o->type == OPT_HEADING) {
            fputs(".SS ", f);
            s_roff(f, o->help);
            fputc('\n', f);
            continue;
        }
        fputs(".TP\n\\fB\\-\\-", f);
        s_roff(f, o->name);
        fputs("\\fR", f);
        if (o->type != OPT_FLAG && o->type != OPT_ACTION && o->metavar) {
            fputs(" \\fI", f);
            s_roff(f, o->metavar);
            fputs("\\fR", f);
        }
        fputc('\n', f);
        s_roff(f, o->help ? o->help : "");
        if (o->type == OPT_ENUM && o->choices) {
            fputs(" One of:", f);
            for (size_t i = 0; o->choices[i]; i++) {
                fputc(' ', f);
                s_roff(f, o->choices[i]);
            }
            fputc('.', f);
        }
        if (o->type == OPT_LIST)
            fputs(" (repeatable)", f);
        if (o->def && o->type != OPT_FLAG) {
            fputs(" Default: ", f);
            s_roff(f, o->def);
            fputc('.', f);
        }
        if (o->env) {
            fputs(" Environment: ", f);
            s_roff(f, o->env);
            fputc('.', f);
        }
        if (o->alias_of) {
            fputs(" Deprecated: the same as \\-\\-", f);
            s_roff(f, o->alias_of);
            fputc('.', f);
        }
        fputc('\n', f);
    }
}

void opt_completion_words(FILE *f, const opt_row *rows)
{
    int first = 1;
    for (const opt_row *o = rows; o && o->name; o++) {
        if ((o->flags & OPT_HIDDEN) || o->type == OPT_HEADING)
            continue;
        fprintf(f, "%s--%s", first ? "" : " ", o->name);
        first = 0;
    }
}

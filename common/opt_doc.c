/* opt_doc.c: documents generated from an option table: man pages (roff) and bash completion.
 * The programs print them from a hidden --help-man / --help-completion, so the build writes
 * them from the very tables the parser uses. */
#include <ctype.h>
#include <string.h>

#include "opt.h"

/* ---- documentation mode (the one state here: set by a program's --help-man only) --------- */

static opt_doc s_mode;
static FILE *s_out;

void opt_doc_mode(opt_doc mode, FILE *f)
{
    s_mode = mode;
    s_out = f;
}

/* Called by opt_parse(): 1 when it wrote the document instead of parsing. */
int opt_doc_emit(const opt_spec *spec, const opt_row *rows);

/* ---- roff -------------------------------------------------------------------------------- */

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
        if (*s == '-')
            fputs("\\-", f);
        else
            fputc(toupper((unsigned char)*s), f);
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

void opt_man_section(FILE *f, const char *title, const char *text)
{
    fputs(".SH ", f);
    s_roff(f, title);
    fputc('\n', f);
    s_roff(f, text);
    fputc('\n', f);
}

static void s_man_row(FILE *f, const opt_row *o)
{
    fputs(".TP\n\\fB\\-\\-", f);
    s_roff(f, o->name);
    fputs("\\fR", f);
    if (o->type != OPT_FLAG && o->type != OPT_ACTION && o->metavar) {
        fputs(" \\fI", f);
        s_roff(f, o->metavar);
        fputs("\\fR", f);
    }
    fputc('\n', f);
    if (o->alias_of) {
        fputs("The old name of \\-\\-", f);
        s_roff(f, o->alias_of);
        fputs(" (deprecated).\n", f);
        return;
    }
    const char *h = o->help ? o->help : "";
    s_roff(f, h);
    if (*h && h[strlen(h) - 1] != '.')
        fputc('.', f);
    if (o->type == OPT_ENUM && o->choices) {
        fputs(" One of:", f);
        for (size_t i = 0; o->choices[i]; i++) {
            fputc(' ', f);
            s_roff(f, o->choices[i]);
        }
        fputc('.', f);
    }
    if (o->flags & OPT_BOUNDED) {
        fprintf(f, " Range: %c%.15g, ", o->flags & OPT_MIN_OPEN ? '(' : '[', o->min);
        if (o->max >= 1e300)
            fputs("inf)", f);
        else
            fprintf(f, "%.15g%c", o->max, o->flags & OPT_MAX_OPEN ? ')' : ']');
        fputc('.', f);
    }
    if (o->type == OPT_LIST)
        fputs(" Repeatable.", f);
    if (o->required)
        fputs(" Required.", f);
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
    fputc('\n', f);
}

void opt_man_options(FILE *f, const char *title, int sub, const opt_row *rows)
{
    if (title) {
        fputs(sub ? ".SS " : ".SH ", f);
        s_roff(f, title);
        fputc('\n', f);
    }
    for (const opt_row *o = rows; o && o->name; o++) {
        if (o->flags & OPT_HIDDEN)
            continue;
        if (o->type == OPT_HEADING) {
            fputs(".PP\n\\fB", f);
            s_roff(f, o->help);
            fputs("\\fR\n", f);
            continue;
        }
        s_man_row(f, o);
    }
}

/* ---- bash completion --------------------------------------------------------------------- */

static int s_takes_value(const opt_row *o)
{
    return o->type != OPT_FLAG && o->type != OPT_ACTION && o->type != OPT_HEADING;
}

/* The option words of rows: all (which 0) or those that take a value (which 1). */
static void s_words(FILE *f, const opt_row *rows, int which)
{
    for (const opt_row *o = rows; o && o->name; o++) {
        if ((o->flags & OPT_HIDDEN) || o->type == OPT_HEADING)
            continue;
        if (which && !s_takes_value(o))
            continue;
        fprintf(f, " --%s", o->name);
    }
}

/* case arms for the values of enum options: their choices. */
static void s_choices(FILE *f, const opt_row *rows, const char *indent)
{
    int any = 0;
    for (const opt_row *o = rows; o && o->name; o++) {
        if (o->type != OPT_ENUM || !o->choices || (o->flags & OPT_HIDDEN))
            continue;
        if (!any)
            fprintf(f, "%scase $prev in\n", indent);
        any = 1;
        fprintf(f, "%s--%s) COMPREPLY=($(compgen -W \"", indent, o->name);
        for (size_t i = 0; o->choices[i]; i++)
            fprintf(f, "%s%s", i ? " " : "", o->choices[i]);
        fprintf(f, "\" -- \"$cur\")); return ;;\n");
    }
    if (any)
        fprintf(f, "%sesac\n", indent);
}

static void s_fn_name(FILE *f, const char *prog)
{
    fputc('_', f);
    for (; *prog; prog++)
        fputc(isalnum((unsigned char)*prog) ? *prog : '_', f);
}

void opt_completion_begin(FILE *f, const char *prog, const opt_row *global,
                          const char *const *commands, size_t n_commands)
{
    fprintf(f, "# bash completion for %s, generated from its option tables at build time.\n", prog);
    s_fn_name(f, prog);
    fputs("()\n{\n    local cur=${COMP_WORDS[COMP_CWORD]} prev=${COMP_WORDS[COMP_CWORD-1]}\n", f);
    fputs("    local gvals=\"", f);
    s_words(f, global, 1);
    fputs(" \"\n    local cmd= opts= vals= i w\n", f);
    if (commands)
        fputs("    for ((i = 1; i < COMP_CWORD; i++)); do\n"
              "        w=${COMP_WORDS[i]}\n"
              "        if [[ \"$gvals\" == *\" $w \"* ]]; then ((i++)); continue; fi\n"
              "        [[ $w == -* ]] && continue\n"
              "        cmd=$w\n"
              "        break\n"
              "    done\n",
              f);
    fputs("    case $cmd in\n    \"\")\n        opts=\"", f);
    s_words(f, global, 0);
    fputs(" --help\"\n        vals=\"$gvals\"\n", f);
    s_choices(f, global, "        ");
    if (commands) {
        fputs("        if [[ $cur != -* && \"$gvals\" != *\" $prev \"* ]]; then\n"
              "            COMPREPLY=($(compgen -W \"",
              f);
        for (size_t i = 0; i < n_commands; i++)
            fprintf(f, "%s%s", i ? " " : "", commands[i]);
        fputs("\" -- \"$cur\"))\n            return\n        fi\n", f);
    }
    fputs("        ;;\n", f);
}

void opt_completion_case(FILE *f, const char *word, const opt_row *rows)
{
    fprintf(f, "    %s)\n        opts=\"", word);
    s_words(f, rows, 0);
    fputs(" --help\"\n        vals=\" ", f);
    s_words(f, rows, 1);
    fputs(" \"\n", f);
    s_choices(f, rows, "        ");
    fputs("        ;;\n", f);
}

void opt_completion_end(FILE *f, const char *prog)
{
    fputs("    esac\n"
          "    if [[ \"$vals\" == *\" $prev \"* ]]; then\n"
          "        COMPREPLY=($(compgen -f -- \"$cur\"))\n"
          "        return\n"
          "    fi\n"
          "    COMPREPLY=($(compgen -W \"$opts\" -- \"$cur\"))\n"
          "}\ncomplete -o default -F ",
          f);
    s_fn_name(f, prog);
    fprintf(f, " %s\n", prog);
}

/* ---- the documentation mode of opt_parse() ---------------------------------------------- */

int opt_doc_emit(const opt_spec *spec, const opt_row *rows)
{
    if (s_mode == OPT_DOC_NONE || !s_out)
        return 0;
    if (s_mode == OPT_DOC_MAN) {
        char title[256];
        snprintf(title, sizeof title, "%s%s%s", spec->prog, spec->args && *spec->args ? " " : "",
                 spec->args ? spec->args : "");
        fputs(".SS ", s_out);
        s_roff(s_out, title);
        fputc('\n', s_out);
        if (spec->summary) {
            s_roff(s_out, spec->summary);
            fputc('\n', s_out);
        }
        opt_man_options(s_out, NULL, 1, rows);
    } else {
        const char *word = strrchr(spec->prog, ' ');
        opt_completion_case(s_out, word ? word + 1 : spec->prog, rows);
    }
    return 1;
}

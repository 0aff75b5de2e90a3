/* cmd_params.c: `lugre params`: the parameter table, presets, friction laws and solver
 * methods, from the core's own tables (no server needed). */
#include <stdio.h>
#include <stdlib.h>

#include "cli.h"

static void s_json(void)
{
    size_t n = 0;
    const lugre_field *f = lugre_fields(&n);
    jw w;
    jw_init(&w, stdout);
    jw_obj(&w, NULL);
    jw_arr(&w, "params");
    for (size_t i = 0; i < n; i++) {
        static const char *const kinds[] = {"param", "input", "initial"};
        jw_obj(&w, NULL);
        jw_str(&w, "name", f[i].name);
        jw_str(&w, "unit", f[i].unit ? f[i].unit : "");
        jw_str(&w, "kind", kinds[f[i].kind]);
        if (f[i].is_law)
            jw_str(&w, "default", lugre_law_name((lugre_law_id)(int)f[i].def));
        else
            jw_num(&w, "default", f[i].def);
        jw_num(&w, "min", f[i].min);
        jw_num(&w, "max", f[i].max);
        jw_bool(&w, "min_open", f[i].min_open);
        jw_str(&w, "doc", f[i].doc ? f[i].doc : "");
        jw_end(&w, '}');
    }
    jw_end(&w, ']');
    size_t np = 0;
    const lugre_preset *p = lugre_presets(&np);
    jw_arr(&w, "presets");
    for (size_t i = 0; i < np; i++) {
        jw_obj(&w, NULL);
        jw_str(&w, "name", p[i].name);
        jw_str(&w, "overrides", p[i].overrides ? p[i].overrides : "");
        jw_str(&w, "doc", p[i].doc ? p[i].doc : "");
        jw_end(&w, '}');
    }
    jw_end(&w, ']');
    jw_arr(&w, "laws");
    for (int i = 0; i < LUGRE_LAW_COUNT; i++)
        jw_str(&w, NULL, lugre_law_name((lugre_law_id)i));
    jw_end(&w, ']');
    jw_arr(&w, "methods");
    for (int i = 0; i < LUGRE_METHOD_COUNT; i++)
        jw_str(&w, NULL, lugre_method_name((lugre_method)i));
    jw_end(&w, ']');
    jw_end(&w, '}');
}

int cmd_params(lugri_cli *cli, int argc, char **argv)
{
    (void)cli;
    int json = 0;
    opt_row opts[] = {{ROW_FLAG("json", &json, "print JSON")}, OPT_ROW_END};
    opt_spec spec =
        CLI_SPEC("lugre params", "",
                 "Prints the parameter table (name, unit, default, range, meaning) that "
                 "--set, set and --vary accept, the presets, the laws and the methods.",
                 0, 0);
    char *pos[CLI_MAXPOS];
    int npos;
    int rc = cli_parse_cmd(&spec, opts, argc, argv, pos, &npos);
    if (rc >= 0)
        return rc;
    if (json) {
        s_json();
        return CLI_EXIT_OK;
    }
    int need = lugre_fields_help(NULL, 0);
    char *buf = need > 0 ? malloc((size_t)need + 1) : NULL;
    if (!buf) {
        fprintf(stderr, "lugre params: out of memory\n");
        return CLI_EXIT_FAIL;
    }
    lugre_fields_help(buf, (size_t)need + 1);
    printf("parameters (name=value):\n  %-8s %-6s %-8s %s  %s\n%s", "name", "unit", "default",
           "range", "meaning", buf);
    free(buf);
    size_t np = 0;
    const lugre_preset *p = lugre_presets(&np);
    printf("\npresets (--preset NAME):\n");
    for (size_t i = 0; i < np; i++)
        printf("  %-18s %s%s%s%s\n", p[i].name, p[i].doc, *p[i].overrides ? " [" : "",
               p[i].overrides, *p[i].overrides ? "]" : "");
    printf("\nlaws (law=NAME):");
    for (int i = 0; i < LUGRE_LAW_COUNT; i++)
        printf(" %s", lugre_law_name((lugre_law_id)i));
    printf("\nmethods (--method M):");
    for (int i = 0; i < LUGRE_METHOD_COUNT; i++)
        printf(" %s", lugre_method_name((lugre_method)i));
    printf("\n");
    return CLI_EXIT_OK;
}

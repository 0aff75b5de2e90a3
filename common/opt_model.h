/* opt_model.h: the model options of every program that makes a session (lugre create,
 * simulate, sweep, linearize, fit, the controllers): --preset and --set as one fragment of
 * option rows, and the one check of what they say, made before anything is sent with the
 * core's own parameter table (the daemon makes the same check again). */
#ifndef LUGRI_COMMON_OPT_MODEL_H
#define LUGRI_COMMON_OPT_MODEL_H

#include <stddef.h>

#include "lugre/sim.h"
#include "opt.h"

/* The rows, bound to a const char *preset and an opt_list set; preset_def is the program's
 * default preset shown in --help (NULL: none, the program asks for --preset). */
#define OPT_MODEL_ROWS(preset, set, preset_def)                                                    \
    {ROW_STR("preset", (preset), "NAME", "the model's preset ('lugre params' lists them)"),        \
     ROW_DEF(preset_def), ROW_FLAGS(OPT_SHOW_DEF)},                                                \
    {                                                                                              \
        ROW_LIST("set", (set), "NAME=VALUE", "a parameter of the preset set to VALUE")             \
    }

/* lugre_model_set() with the programs' words: an unknown name gets "did you mean" and the
 * pointer 'lugre params'; errors start with flag ("--set"; NULL for a positional assignment). */
int opt_model_set(lugre_model *m, const char *flag, const char *assignment, char *err,
                  size_t errlen);
/* The model of preset (NULL: paper-fig4) with the assignments of set (may be NULL), built and
 * validated as the daemon will; into out when not NULL. On error one line into err. */
int opt_model_check(const char *preset, const opt_list *set, lugre_model *out, char *err,
                    size_t errlen);

#endif

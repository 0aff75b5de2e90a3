/* states.h: the FMU states an instance has handed out, shared by the FMI 3 and FMI 2 front
 * ends. A handle from the importer is looked up on the instance's list before it is ever
 * dereferenced (an importer that passes a state where its address is due must get an error,
 * not a crash). Each call returns 0 (or a handle) on success, -1 (or NULL) after logging why
 * through the instance's logger. */
#ifndef LUGRI_FMU_STATES_H
#define LUGRI_FMU_STATES_H

#include <stddef.h>

#include "instance.h"

/* Saves the instance's state into *handle (a new state when *handle is NULL). */
int lugri_fmu_states_save(lugri_fmu *f, void **handle);
int lugri_fmu_states_restore(lugri_fmu *f, const void *handle);
/* Frees *handle and sets it to NULL; a NULL *handle is no error. */
int lugri_fmu_states_release(lugri_fmu *f, void **handle);
int lugri_fmu_states_size(lugri_fmu *f, const void *handle, size_t *size);
int lugri_fmu_states_serialize(lugri_fmu *f, const void *handle, void *buf, size_t size);
/* Reads a serialized state into *handle (a new state when *handle is NULL). */
int lugri_fmu_states_deserialize(lugri_fmu *f, const void *buf, size_t size, void **handle);
/* Frees those the importer did not free (lugri_fmu_free calls it). */
void lugri_fmu_states_free_all(lugri_fmu *f);

#endif

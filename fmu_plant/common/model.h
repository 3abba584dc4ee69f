/*
 * The model interface of this project's FMUs, in the style of modelica/Reference-FMUs: everything an FMU does
 * that is not FMI. One generic glue per FMI version (fmi2/fmi2Functions.c, fmi3/fmi3Functions.c) maps the
 * standard's functions onto these, for every model: the SCARA plants (common/instance.c) and the exported
 * controller (controller/fmi/ctrl_model.c). No FMI type appears here.
 */
#ifndef FMU_MODEL_H
#define FMU_MODEL_H

#include <stddef.h>

/* Status codes: identical numbering in FMI 2.0 and FMI 3.0. */
typedef enum { ST_OK = 0, ST_WARNING = 1, ST_DISCARD = 2, ST_ERROR = 3, ST_FATAL = 4 } Status;

typedef void (*LogFn)(void *env, const char *instance_name, Status status, const char *category, const char *message);

typedef struct Model Model;

/* The token the importer's GUID (FMI 2.0) or instantiation token (FMI 3.0) must equal, or NULL for no check;
 * the instance name used when the importer gives none. */
const char *model_token(void);
const char *model_default_name(void);

/* A new instance; resources: the FMU's resources folder as a native path (may be NULL); on failure NULL, with
 * the reason logged through log. */
Model *model_new(const char *name, const char *resources, LogFn log, void *log_env, int logging_on);
void model_free(Model *m);
void model_set_logging(Model *m, int on);
/* A message to the importer (printf-style; '%' removed from the result, since importers may format it again). */
void model_log(Model *m, Status status, const char *fmt, ...);

Status model_setup(Model *m, double start_time); /* the experiment's start (before initialisation) */
Status model_enter_init(Model *m);
Status model_exit_init(Model *m);
Status model_terminate(Model *m);
void model_reset(Model *m);
double model_time(const Model *m);

/* Variables by value reference: Float64 (FMI 2.0 Real), integers (FMI 2.0 Integer, FMI 3.0 Int32, and Int64 for
 * enumerations) and Booleans. */
Status model_get_float64(Model *m, const unsigned *vr, size_t n, double *value);
Status model_set_float64(Model *m, const unsigned *vr, size_t n, const double *value);
Status model_get_int(Model *m, const unsigned *vr, size_t n, int *value);
Status model_set_int(Model *m, const unsigned *vr, size_t n, const int *value);
Status model_get_bool(Model *m, const unsigned *vr, size_t n, int *value);
Status model_set_bool(Model *m, const unsigned *vr, size_t n, const int *value);

/* One communication step from t of h [s]. */
Status model_do_step(Model *m, double t, double h);

/* FMU state: an exact copy of the instance's data (a model without it answers ST_ERROR, logged). *state is
 * allocated on first use and reused after; serialisation is a byte copy. */
Status model_save_state(Model *m, void **state);
Status model_restore_state(Model *m, const void *state);
void model_free_state(void **state);
size_t model_state_size(const Model *m);
Status model_serialize_state(Model *m, const void *state, unsigned char *bytes, size_t size);
Status model_deserialize_state(Model *m, const unsigned char *bytes, size_t size, void **state);

#endif

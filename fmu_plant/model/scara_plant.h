/* The two-axis SCARA as the generic plant instance (common/instance.c) takes a model: copied into an FMU's
 * sources as plant.h. */
#ifndef PLANT_H
#define PLANT_H

#include "scara.h"

#define PLANT_NU 2
#define PLANT_NX SCARA_NX
#define PLANT_NOUT 2 /* x_load, y_load */

typedef ScaraParams PlantParams;
typedef ScaraInertia PlantConst;
typedef ScaraState PlantState;

static inline void plant_default_params(PlantParams *p) { scara_default_params(p); }
static inline const char *plant_check(const PlantParams *p) { return scara_check_params(p); }

static inline const char *plant_prepare(const PlantParams *p, PlantConst *c) {
    scara_inertia(p, c);
    return (c->a1 + c->j <= 0.0 || c->a2 + c->j <= 0.0) ? "mass matrix not positive definite" : 0;
}

static inline void plant_init_modes(const PlantParams *p, PlantState *st) { scara_init_modes(p, st); }
static inline long plant_substeps(const PlantParams *p, double h) { return scara_substeps(p, h); }
static inline int plant_advance(const PlantParams *p, const PlantConst *c, PlantState *st, const double *u,
                                long n_sub) {
    return scara_advance(p, c, st, u, n_sub);
}
static inline int plant_saturate(const PlantParams *p, const double *u_in, double *u) {
    return scara_saturate(p, u_in, u);
}
static inline void plant_outputs(const PlantParams *p, const PlantState *st, double out[PLANT_NOUT]) {
    scara_load_position(p, st->x, &out[0], &out[1]);
}

#endif

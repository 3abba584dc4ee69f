/* The four-axis SCARA as the generic plant instance (common/instance.c) takes a model: copied into an FMU's
 * sources as plant.h. */
#ifndef PLANT_H
#define PLANT_H

#include "scara4.h"

#define PLANT_NU SCARA4_NU
#define PLANT_NX SCARA4_NX
#define PLANT_NOUT 4 /* x_load, y_load, z_load, hand_angle */

typedef Scara4Params PlantParams;
typedef Scara4Dyn PlantConst;
typedef Scara4State PlantState;

static inline void plant_default_params(PlantParams *p) { scara4_default_params(p); }
static inline const char *plant_check(const PlantParams *p) { return scara4_check_params(p); }

static inline const char *plant_prepare(const PlantParams *p, PlantConst *c) {
    scara4_dynamics(p, c);
    return (c->a1 <= 0.0 || c->a2 <= 0.0 || c->JhT <= 0.0 || c->m_z <= 0.0) ? "mass matrix not positive definite"
                                                                            : 0;
}

static inline void plant_init_modes(const PlantParams *p, PlantState *st) { scara4_init_modes(p, st); }
static inline long plant_substeps(const PlantParams *p, double h) { return scara4_substeps(p, h); }
static inline int plant_advance(const PlantParams *p, const PlantConst *c, PlantState *st, const double *u,
                                long n_sub) {
    return scara4_advance(p, c, st, u, n_sub);
}
static inline int plant_saturate(const PlantParams *p, const double *u_in, double *u) {
    return scara4_saturate(p, u_in, u);
}
static inline void plant_outputs(const PlantParams *p, const PlantState *st, double out[PLANT_NOUT]) {
    scara4_load(p->L, p->E, st->x, out);
}

#endif

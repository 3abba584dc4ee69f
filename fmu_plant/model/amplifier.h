/*
 * The amplifier's current loop, for every plant model: each motor's torque follows its command through a
 * first-order lag of time constant tau_amp = 1 / (2 pi bandwidth). A motor the amplifier leaves has its command
 * at 0 V, so its current decays through the same lag, and the one it serves next builds up from where its own
 * decayed to: the transient a shared amplifier has at every switch. tau_amp = 0 is the ideal amplifier: the
 * command itself, the same doubles, so the plant is bit for bit the one without the lag.
 */
#ifndef AMPLIFIER_H
#define AMPLIFIER_H

#include <math.h>

/* The lag over one sub-step h: what is left of a step after it (a) and its mean over it (m); ideal: no lag. */
typedef struct {
    double a, m;
    int ideal;
} AmplifierStep;

static inline AmplifierStep amplifier_step(double tau, double h) {
    AmplifierStep g = {0.0, 0.0, !(tau > 0.0)};
    if (!g.ideal) {
        g.a = exp(-h / tau);
        g.m = tau / h * (1.0 - g.a);
    }
    return g;
}

/* One sub-step of n motors' lags from state[] (the commands the currents correspond to, [V]) towards u[]
 * (held over it): mean[] gets each lag's exact mean over the sub-step, what the torque integrates to, and
 * state[] its value at the end. *ready = 0 starts the lags at u (no transient at the start of a run). */
static inline void amplifier_substep(int n, const AmplifierStep *g, const double *u, double *state, int *ready,
                                     double *mean) {
    int i;
    if (g->ideal) {
        for (i = 0; i < n; i++) mean[i] = u[i];
        return;
    }
    if (!*ready) {
        for (i = 0; i < n; i++) state[i] = u[i];
        *ready = 1;
    }
    for (i = 0; i < n; i++) {
        mean[i] = u[i] + (state[i] - u[i]) * g->m;
        state[i] = u[i] + (state[i] - u[i]) * g->a;
    }
}

#endif

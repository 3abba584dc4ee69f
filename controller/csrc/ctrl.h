/* A controller as a drive runs it, with no FMI in it: it latches the motor encoders at every plant step,
 * computes at its own rate (a controller sample every `ratio` plant steps) and holds the command between.
 *
 * Everything it needs is in one data file written at export (controller.export_data): the kind (the MPC
 * with its UKF, or the switched LTI), the dimensions, and every precomputed array (reference, LTV and MPC
 * data, filter weights and noise). ctrl_open reads it into one allocation; nothing is allocated after.
 * The file is a sequence of named arrays: an 8-byte magic "SCTRL001", then per array a 32-byte NUL-padded
 * name, an int32 type (0 float64, 1 int32, 2 int8, 3 uint8), an int32 of padding, an int64 count, and
 * the data, padded to 8 bytes. Little-endian.
 */
#ifndef SCARA_CTRL_H
#define SCARA_CTRL_H

#include <stddef.h>

#define CTRL_MPC 0
#define CTRL_LTI 1

typedef struct Ctrl Ctrl;

/* Read the data file and set the controller up; NULL with a message in err (err_size bytes) on failure. */
Ctrl *ctrl_open(const char *path, char *err, size_t err_size);
void ctrl_close(Ctrl *c);

/* Back to before the first plant step (as after ctrl_open). */
void ctrl_reset(Ctrl *c);

/* One plant step: the motor encoders' counts (n_motors), or with angles != NULL the motor angles [rad],
 * quantised here by the exported encoder model. On a controller tick the command is computed. Returns the
 * solver status of the last controller sample (0 optimal, 1, 2 fallbacks, 3 failed), or -1 when the
 * estimator failed (the command is then held). */
int ctrl_step(Ctrl *c, const int *counts, const double *angles);

/* The command held now [V] (n_motors), the service pattern it applies (controller.topology: which motor
 * each amplifier serves; 0 with one pattern), whether the run is past the end of the precomputed reference
 * (the final pose held). */
const double *ctrl_command(const Ctrl *c);
int ctrl_pattern(const Ctrl *c);
int ctrl_past_end(const Ctrl *c);
int ctrl_status(const Ctrl *c);
int ctrl_motors(const Ctrl *c);
int ctrl_kind(const Ctrl *c);

/* The plant steps taken since ctrl_open or ctrl_reset, and the plant step the controller was exported for [s]:
 * the time a master must be at is ctrl_ticks * ctrl_plant_step. */
long ctrl_ticks(const Ctrl *c);
double ctrl_plant_step(const Ctrl *c);

/* Whether a master's communication step (t, h) [s] is the next plant step: h equals the exported step and t
 * the controller's own time, each within 0.1 % of the step (any other rate is refused; the round-off of a
 * master that accumulates t += h stays far inside it). Returns 0, or -1 with the expected and the received
 * values in msg (msg_size bytes); the controller is unchanged either way. */
int ctrl_check_step(const Ctrl *c, double t, double h, char *msg, size_t msg_size);

/* The UKF's noise levels, tunable (kind MPC): 0 process_std [rad/s^2/sqrt(Hz)], 1 arm_process_std (a negative
 * value: process_std / n), 2 disturbance_std [N m/sqrt(s)], 3 r_scale. Q, Q_fine and R follow at once, by the
 * formulas of controller.ukf.noise_matrices. Returns 0, or -1 (no such level, not an MPC, value out of range). */
int ctrl_set_noise(Ctrl *c, int which, double value);
double ctrl_noise(const Ctrl *c, int which);

/* A scalar of the data file by name (the exported settings), or def if absent. */
double ctrl_scalar(const Ctrl *c, const char *name, double def);

#endif

/* rps3leg — simulated leg drives as a realtime HAL component, so a loop
 * closes inside LinuxCNC without hardware; the models `rps3.simulate` runs,
 * discretized exactly at the servo period:
 *   drive=control (default): the identified legs (3.26), rps3-sim's ARX
 *     plant, driven in control units (rps3ccpm's output=control);
 *   drive=velocity: velocity-mode drives, each leg's first-order velocity
 *     loop (time_constant=t1,t2,t3 s, max_velocity= m/s: the machine file's
 *     [velocity_drive]), driven in mm/s (rps3ccpm's output=velocity);
 *   drive=position: position-mode drives fed steps (the machine file's
 *     [rig] drives: delay=t1,t2,t3 s, frequency=w1,w2,w3 rad/s,
 *     damping=z1,z2,z3), each following its step count through a pure
 *     delay and a second-order position loop; the steps a step generator
 *     emitted since the last period are taken as spread evenly over it.
 *
 * Module parameters: start=l1,l2,l3 (m; default: the thesis machine's home
 *   pose), period=ns (the servo period the legs are opened for at load,
 *   default 1000000: the realtime function opens nothing; in a thread of
 *   another period the legs hold and fault is raised), slowdown=f1,f2,f3
 *   (>= 1; default 1,1,1; control only), drive=,
 *   time_constant=, max_velocity= (velocity only), delay=, frequency=,
 *   damping=, step= (m per step, default 1e-6) (position only).
 * Function: rps3leg.update (floating point; control and velocity: last in
 *   the servo thread, stepping the legs to the next period under this
 *   period's command; position: first, after the step generator's
 *   capture-position, moving the legs over the period the counted steps
 *   were emitted in).
 * Pins: rps3leg.N.drive (float in, control units or mm/s; control and
 *   velocity) or rps3leg.N.counts (s32 in, steps since power-up, which is at
 *   start; position), rps3leg.N.pos-fb (float out, mm), rps3leg.fault (bit
 *   out: a step was refused, the legs hold).
 */
#include "rtapi.h"
#include "rtapi_app.h"
#include "hal.h"
#include "rps3.h"
#include "rps3hal.h"

MODULE_LICENSE("Dual MIT/GPL");
MODULE_AUTHOR("rps3");
MODULE_DESCRIPTION("rps3 identified leg drives (3.26), simulated");

static char *start[3];
RTAPI_MP_ARRAY_STRING(start, 3, "start leg lengths, m");
static char *slowdown[3];
RTAPI_MP_ARRAY_STRING(slowdown, 3, "per-leg slowdown factors (>= 1)");
static char *drive = "control";
RTAPI_MP_STRING(drive, "leg drives: control (identified legs), velocity or position (mode of the drives)");
static char *time_constant[3];
RTAPI_MP_ARRAY_STRING(time_constant, 3, "velocity drives: each leg's velocity-loop time constant, s");
static char *max_velocity[1];
RTAPI_MP_ARRAY_STRING(max_velocity, 1, "velocity drives: velocity limit, m/s");
static char *delay[3];
RTAPI_MP_ARRAY_STRING(delay, 3, "position drives: each leg's pure delay, s");
static char *frequency[3];
RTAPI_MP_ARRAY_STRING(frequency, 3, "position drives: each leg's position-loop natural frequency, rad/s");
static char *damping[3];
RTAPI_MP_ARRAY_STRING(damping, 3, "position drives: each leg's position-loop damping ratio");
static char *step[1];
RTAPI_MP_ARRAY_STRING(step, 1, "position drives: leg travel of one step, m (default 1e-6)");
static int period = 1000000;
RTAPI_MP_INT(period, "servo period the legs are opened for, ns");

struct rps3leg {
    hal_float_t *drive[3], *fb[3];
    hal_s32_t *counts[3];
    hal_bit_t *fault;
    int legs;           /* opened at load, closed at exit */
};

static struct rps3leg *self;
static int comp_id = -1;
static rps3_legs start_legs;
static rps3_vector slow = {{1.0, 1.0, 1.0}};
enum { CONTROL, VELOCITY, POSITION };
static int kind = CONTROL;          /* drive= */
static rps3_vector tau;             /* velocity: time constants, s */
static double vmax;                 /* velocity: velocity limit, m/s */
static rps3_vector lag, omega, zeta; /* position: delay s, frequency rad/s, damping */
static double step_m = 1e-6;        /* position: m per step */

static int open_legs(long period) {
    double t = period * 1e-9;
    switch (kind) {
    case VELOCITY: return rps3_velocity_legs_open(t, start_legs, tau, vmax);
    case POSITION: return rps3_position_legs_open(t, start_legs, lag, omega, zeta, step_m);
    default: return rps3_legs_open(t, start_legs, slow);
    }
}

static void update(void *arg, long thread_period) {
    rps3_vector u;
    rps3_leg_state s;
    int i;
    (void)arg;
    if (thread_period != period) {
        /* The models are discretized for period= only. */
        *self->fault = 1;
        return;
    }
    /* mm/s to the model's m/s; steps to m; control units as they are. */
    for (i = 0; i < 3; i++)
        u.v[i] = kind == VELOCITY ? *self->drive[i] * 1e-3
               : kind == POSITION ? *self->counts[i] * step_m
               : *self->drive[i];
    s = rps3_legs_step(self->legs, u);
    if (s.status != RPS3_OK) {
        *self->fault = 1;
        return;
    }
    for (i = 0; i < 3; i++) *self->fb[i] = s.legs.length[i] * 1e3;
}

int rtapi_app_main(void) {
    int r, i;
    if (rps3_check_abi("rps3leg") < 0) return -EINVAL;
    r = rps3_parse_numbers("rps3leg", "start", start, 3, start_legs.length);
    if (r < 0) return -EINVAL;
    if (r == 1) {
        int k = rps3_kinematics_open(rps3_thesis_geometry(), RPS3_MODEL_THESIS);
        rps3_inverse_result home = rps3_inverse(k, rps3_kinematics_home(k));
        rps3_kinematics_close(k);
        if (home.status != RPS3_OK) return -EINVAL;
        start_legs = home.legs;
    }
    if (rps3_parse_numbers("rps3leg", "slowdown", slowdown, 3, slow.v) < 0) return -EINVAL;
    if (strcmp(drive, "velocity") == 0) {
        kind = VELOCITY;
        if (rps3_parse_numbers("rps3leg", "time_constant", time_constant, 3, tau.v) != 0 ||
            rps3_parse_numbers("rps3leg", "max_velocity", max_velocity, 1, &vmax) != 0) {
            rtapi_print_msg(RTAPI_MSG_ERR, "rps3leg: drive=velocity needs time_constant= (3) and max_velocity=\n");
            return -EINVAL;
        }
    } else if (strcmp(drive, "position") == 0) {
        kind = POSITION;
        if (rps3_parse_numbers("rps3leg", "delay", delay, 3, lag.v) != 0 ||
            rps3_parse_numbers("rps3leg", "frequency", frequency, 3, omega.v) != 0 ||
            rps3_parse_numbers("rps3leg", "damping", damping, 3, zeta.v) != 0 ||
            rps3_parse_numbers("rps3leg", "step", step, 1, &step_m) < 0) {
            rtapi_print_msg(RTAPI_MSG_ERR, "rps3leg: drive=position needs delay=, frequency= and damping= (3 each)\n");
            return -EINVAL;
        }
    } else if (strcmp(drive, "control") != 0) {
        rtapi_print_msg(RTAPI_MSG_ERR, "rps3leg: drive must be control, velocity or position, not '%s'\n", drive);
        return -EINVAL;
    }
    if (period < 10000 || period > 100000000) {
        rtapi_print_msg(RTAPI_MSG_ERR, "rps3leg: period must be 10000..100000000 ns, not %d\n", period);
        return -EINVAL;
    }
    comp_id = hal_init("rps3leg");
    if (comp_id < 0) return comp_id;
    self = hal_malloc(sizeof(*self));
    if (!self) goto fail;
    self->legs = -1;
    for (i = 0; i < 3; i++) {
        if ((kind == POSITION
                 ? hal_pin_s32_newf(HAL_IN, &self->counts[i], comp_id, "rps3leg.%d.counts", i)
                 : hal_pin_float_newf(HAL_IN, &self->drive[i], comp_id, "rps3leg.%d.drive", i)) < 0 ||
            hal_pin_float_newf(HAL_OUT, &self->fb[i], comp_id, "rps3leg.%d.pos-fb", i) < 0)
            goto fail;
        *self->fb[i] = start_legs.length[i] * 1e3;
    }
    if (hal_pin_bit_newf(HAL_OUT, &self->fault, comp_id, "rps3leg.fault") < 0) goto fail;
    self->legs = open_legs(period);
    if (self->legs < 0) {
        rtapi_print_msg(RTAPI_MSG_ERR, "rps3leg: the leg models refused their settings (error %d)\n", self->legs);
        goto fail;
    }
    if (hal_export_funct("rps3leg.update", update, 0, 1, 0, comp_id) < 0) goto fail;
    hal_ready(comp_id);
    return 0;
fail:
    if (self && self->legs >= 0) rps3_legs_close(self->legs);
    self = NULL;
    hal_exit(comp_id);
    return -EINVAL;
}

void rtapi_app_exit(void) {
    if (self && self->legs >= 0) rps3_legs_close(self->legs);
    hal_exit(comp_id);
}

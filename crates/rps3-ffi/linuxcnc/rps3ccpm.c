/* rps3ccpm — rps3's contour controller as a realtime HAL component.
 *
 * One instance closes the loop of the three legs in the servo thread:
 * inputs the joint position commands (joint.N.motor-pos-cmd, mm) and the
 * legs' feedback (mm); outputs the drive commands (the leg model's control
 * units). The law is rps3-core's: pid (uncoupled, Fig. 4.16), ccs (Fig.
 * 3.3) or ccpm (Fig. 3.4). The reference pose is recovered from the joint
 * commands by forward kinematics, its rate by backward difference.
 *
 * Module parameters: law=pid|ccs|ccpm (default ccpm), model=thesis|exact,
 *   and the machine as rps3kins takes it (base=, platform=, stroke=, workspace=).
 * Function: rps3ccpm.update (floating point; put it after motion-controller
 *   and before the drives in the servo thread).
 * Pins (rps3ccpm.*):
 *   joint.N.pos-cmd, joint.N.pos-fb (float in, mm); joint.N.drive (float out);
 *   enable (bit in: false holds the drives at 0; a rising edge resets the
 *   controller at rest at the feedback); fault (bit out, latched until
 *   enable falls: wire it to joint.N.amp-fault-in); fault-cause (s32 out:
 *   1 measurement, 2 forward kinematics, 3 reference, 4 command);
 *   saturated (bit out); fk-iterations (u32 out); contour-error-z (mm),
 *   contour-error-a, contour-error-b (deg), tracking-error-z/a/b (float out).
 * Parameters (RW, per mm of error as the thesis prints them; defaults:
 *   Table 3.1 for the law): kp, ki, kd (leg PID), contour-kp, contour-ki
 *   (CCS, CCPM), precomp-kv (1/s), precomp-ki (1/s^2) (CCPM); max-command.
 *   Changed gains take effect on the next cycle; a refused set (negative,
 *   non-finite) raises fault.
 */
#include "rtapi.h"
#include "rtapi_app.h"
#include "hal.h"
#include "rps3.h"
#include "rps3hal.h"

MODULE_LICENSE("Dual MIT/GPL");
MODULE_AUTHOR("rps3");
MODULE_DESCRIPTION("rps3 contour controller (PID, CCS, CCPM) for three legs");

static char *law = "ccpm";
RTAPI_MP_STRING(law, "position law: pid, ccs or ccpm");
RPS3_MACHINE_PARAMETERS;

struct rps3ccpm {
    hal_float_t *cmd[3], *fb[3], *drive[3];
    hal_bit_t *enable, *fault, *saturated;
    hal_s32_t *fault_cause;
    hal_u32_t *fk_iterations;
    hal_float_t *contour[3], *tracking[3];
    hal_float_t kp, ki, kd, contour_kp, contour_ki, precomp_kv, precomp_ki, max_command;
    rps3_gains applied;   /* what the controller runs, SI */
    int was_enabled;
    long period;          /* ns the controller was opened for */
    int controller;
};

static struct rps3ccpm *self;
static int comp_id = -1, kinematics = -1, law_code = RPS3_LAW_CCPM;

#define DEG (M_PI / 180.0)

static rps3_gains gains_from_params(void) {
    rps3_gains g;
    g.position[0] = self->kp * 1e3;
    g.position[1] = self->ki * 1e3;
    g.position[2] = self->kd * 1e3;
    g.contour[0] = self->contour_kp * 1e3;
    g.contour[1] = self->contour_ki * 1e3;
    g.precompensation[0] = self->precomp_kv;
    g.precompensation[1] = self->precomp_ki;
    return g;
}

static void hold(void) {
    int i;
    for (i = 0; i < 3; i++) *self->drive[i] = 0.0;
}

static void update(void *arg, long period) {
    rps3_legs cmd, fb;
    rps3_cycle out;
    rps3_gains g;
    int i;
    (void)arg;
    if (!*self->enable) {
        self->was_enabled = 0;
        *self->fault = 0;
        *self->fault_cause = 0;
        hold();
        return;
    }
    for (i = 0; i < 3; i++) {
        cmd.length[i] = *self->cmd[i] * 1e-3;
        fb.length[i] = *self->fb[i] * 1e-3;
    }
    if (self->controller < 0 || period != self->period) {
        rps3_controller_config c;
        if (self->controller >= 0) rps3_controller_close(self->controller);
        c.law = law_code;
        c.period = period * 1e-9;
        c.max_command = self->max_command;
        c.gains = gains_from_params();
        self->controller = rps3_controller_open(kinematics, c);
        self->period = period;
        self->applied = c.gains;
        self->was_enabled = 0;
        if (self->controller < 0) {
            *self->fault = 1;
            *self->fault_cause = self->controller;
            hold();
            return;
        }
    }
    if (!self->was_enabled) {
        int r = rps3_controller_reset(self->controller, fb, cmd);
        self->was_enabled = 1;
        if (r != RPS3_OK) {
            *self->fault = 1;
            *self->fault_cause = RPS3_FAULT_MEASUREMENT;
        }
    }
    g = gains_from_params();
    if (memcmp(&g, &self->applied, sizeof(g)) != 0) {
        if (rps3_controller_set_gains(self->controller, g) == RPS3_OK) {
            self->applied = g;
        } else {
            *self->fault = 1;
            *self->fault_cause = RPS3_FAULT_COMMAND;
        }
    }
    out = rps3_controller_cycle(self->controller, cmd, fb);
    if (out.status != RPS3_OK) {
        *self->fault = 1;
        if (out.fault) *self->fault_cause = out.fault;
    }
    for (i = 0; i < 3; i++) *self->drive[i] = out.command[i];
    *self->saturated = out.saturated != 0;
    *self->fk_iterations = out.fk_iterations;
    *self->contour[0] = out.contour_error[0] * 1e3;
    *self->contour[1] = out.contour_error[1] / DEG;
    *self->contour[2] = out.contour_error[2] / DEG;
    *self->tracking[0] = out.tracking_error[0] * 1e3;
    *self->tracking[1] = out.tracking_error[1] / DEG;
    *self->tracking[2] = out.tracking_error[2] / DEG;
}

static int make_pins(void) {
    static const char axis[3] = {'z', 'a', 'b'};
    int i;
    for (i = 0; i < 3; i++) {
        if (hal_pin_float_newf(HAL_IN, &self->cmd[i], comp_id, "rps3ccpm.joint.%d.pos-cmd", i) < 0 ||
            hal_pin_float_newf(HAL_IN, &self->fb[i], comp_id, "rps3ccpm.joint.%d.pos-fb", i) < 0 ||
            hal_pin_float_newf(HAL_OUT, &self->drive[i], comp_id, "rps3ccpm.joint.%d.drive", i) < 0 ||
            hal_pin_float_newf(HAL_OUT, &self->contour[i], comp_id, "rps3ccpm.contour-error-%c", axis[i]) < 0 ||
            hal_pin_float_newf(HAL_OUT, &self->tracking[i], comp_id, "rps3ccpm.tracking-error-%c", axis[i]) < 0)
            return -1;
    }
    if (hal_pin_bit_newf(HAL_IN, &self->enable, comp_id, "rps3ccpm.enable") < 0 ||
        hal_pin_bit_newf(HAL_OUT, &self->fault, comp_id, "rps3ccpm.fault") < 0 ||
        hal_pin_bit_newf(HAL_OUT, &self->saturated, comp_id, "rps3ccpm.saturated") < 0 ||
        hal_pin_s32_newf(HAL_OUT, &self->fault_cause, comp_id, "rps3ccpm.fault-cause") < 0 ||
        hal_pin_u32_newf(HAL_OUT, &self->fk_iterations, comp_id, "rps3ccpm.fk-iterations") < 0)
        return -1;
    if (hal_param_float_newf(HAL_RW, &self->kp, comp_id, "rps3ccpm.kp") < 0 ||
        hal_param_float_newf(HAL_RW, &self->ki, comp_id, "rps3ccpm.ki") < 0 ||
        hal_param_float_newf(HAL_RW, &self->kd, comp_id, "rps3ccpm.kd") < 0 ||
        hal_param_float_newf(HAL_RW, &self->contour_kp, comp_id, "rps3ccpm.contour-kp") < 0 ||
        hal_param_float_newf(HAL_RW, &self->contour_ki, comp_id, "rps3ccpm.contour-ki") < 0 ||
        hal_param_float_newf(HAL_RW, &self->precomp_kv, comp_id, "rps3ccpm.precomp-kv") < 0 ||
        hal_param_float_newf(HAL_RW, &self->precomp_ki, comp_id, "rps3ccpm.precomp-ki") < 0 ||
        hal_param_float_newf(HAL_RW, &self->max_command, comp_id, "rps3ccpm.max-command") < 0)
        return -1;
    return 0;
}

int rtapi_app_main(void) {
    rps3_gains d;
    if (strcmp(law, "pid") == 0) law_code = RPS3_LAW_PID;
    else if (strcmp(law, "ccs") == 0) law_code = RPS3_LAW_CCS;
    else if (strcmp(law, "ccpm") == 0) law_code = RPS3_LAW_CCPM;
    else {
        rtapi_print_msg(RTAPI_MSG_ERR, "rps3ccpm: law must be pid, ccs or ccpm, not '%s'\n", law);
        return -EINVAL;
    }
    kinematics = rps3_open_machine("rps3ccpm", model, base, platform, stroke, workspace);
    if (kinematics < 0) return -EINVAL;
    comp_id = hal_init("rps3ccpm");
    if (comp_id < 0) goto fail;
    self = hal_malloc(sizeof(*self));
    if (!self || make_pins() < 0) goto fail;
    d = rps3_thesis_gains(law_code);
    self->kp = d.position[0] * 1e-3;
    self->ki = d.position[1] * 1e-3;
    self->kd = d.position[2] * 1e-3;
    self->contour_kp = d.contour[0] * 1e-3;
    self->contour_ki = d.contour[1] * 1e-3;
    self->precomp_kv = d.precompensation[0];
    self->precomp_ki = d.precompensation[1];
    self->max_command = 1000.0;
    self->controller = -1;
    self->period = 0;
    self->was_enabled = 0;
    if (hal_export_funct("rps3ccpm.update", update, 0, 1, 0, comp_id) < 0) goto fail;
    hal_ready(comp_id);
    return 0;
fail:
    if (comp_id >= 0) hal_exit(comp_id);
    rps3_kinematics_close(kinematics);
    return -EINVAL;
}

void rtapi_app_exit(void) {
    if (self && self->controller >= 0) rps3_controller_close(self->controller);
    rps3_kinematics_close(kinematics);
    hal_exit(comp_id);
}

/* rps3ccpm — rps3's contour controller as a realtime HAL component.
 *
 * Each instance closes the loop of one machine's three legs in the servo
 * thread: inputs the joint position commands (joint.N.motor-pos-cmd, mm)
 * and the legs' feedback (mm); outputs the drive commands (the leg model's
 * control units). The law is rps3-core's: pid (uncoupled, Fig. 4.16), ccs
 * (Fig. 3.3) or ccpm (Fig. 3.4). The reference pose is recovered from the
 * joint commands by forward kinematics, its rate by backward difference.
 *
 * Module parameters (as LinuxCNC components take them):
 *   count=N (1..8, default 1: instances rps3ccpm.0 .. rps3ccpm.N-1) or
 *   names=a,b,... (instances named so; not with count);
 *   law=pid|ccs|ccpm, one for every instance or one per instance in order
 *   (default ccpm);
 *   period=ns, the servo period the controllers are opened for at load
 *   (default 1000000; the realtime function never opens anything: run in
 *   a thread of another period, an instance faults with cause 6);
 *   model=thesis|exact and the machine as rps3kins takes it (base=,
 *   platform=, stroke=, workspace=), shared by every instance.
 * Function per instance: NAME.update (floating point; after
 *   motion-controller and before the drives in the servo thread).
 * Pins (NAME.*):
 *   joint.N.pos-cmd, joint.N.pos-fb (float in, mm); joint.N.drive (float out);
 *   enable (bit in: false holds the drives at 0; a rising edge resets the
 *   controller at rest at the feedback); fault (bit out, latched until
 *   enable falls: wire it to joint.N.amp-fault-in); fault-cause (s32 out,
 *   never negative: 0 none, 1 measurement, 2 forward kinematics, 3
 *   reference, 4 command — the controller's RPS3_FAULT_* — and 6
 *   configuration: a refused gain set, or a thread period other than period=);
 *   saturated (bit out); fk-iterations (u32 out); contour-error-z (mm),
 *   contour-error-a, contour-error-b (deg), tracking-error-z/a/b (float out).
 * Parameters (RW, per instance; defaults: Table 3.1 for the law):
 *   kp, ki, kd (leg PID), contour-kp, contour-ki (CCS, CCPM): control units
 *   per mm of error (per mm·s, per mm/s), as the thesis prints them: the
 *   core's SI gains (per m) are these × 1000. precomp-kv (1/s), precomp-ki
 *   (1/s²) (CCPM): the same in both. max-command (control units).
 *   Changed gains take effect on the next cycle; a refused set (negative,
 *   non-finite) raises fault with cause 6 and the last good set runs on.
 */
#include "rtapi.h"
#include "rtapi_app.h"
#include "hal.h"
#include "rps3.h"
#include "rps3hal.h"

MODULE_LICENSE("Dual MIT/GPL");
MODULE_AUTHOR("rps3");
MODULE_DESCRIPTION("rps3 contour controller (PID, CCS, CCPM) for three legs");

/* At most as many instances as the library has controller handles. */
#define MAX_INSTANCES RPS3_CONTROLLER_SLOTS
/* fault-cause beyond the library's RPS3_FAULT_* (1..5): the configuration. */
#define FAULT_CONFIGURATION 6

static int count = 0;
RTAPI_MP_INT(count, "number of instances, 1..8 (default 1)");
static char *names[MAX_INSTANCES];
RTAPI_MP_ARRAY_STRING(names, MAX_INSTANCES, "instance names (instead of count)");
static char *law[MAX_INSTANCES];
RTAPI_MP_ARRAY_STRING(law, MAX_INSTANCES, "position law pid, ccs or ccpm: one for all or one per instance");
static int period = 1000000;
RTAPI_MP_INT(period, "servo period the controllers are opened for, ns");
RPS3_MACHINE_PARAMETERS;

struct rps3ccpm {
    hal_float_t *cmd[3], *fb[3], *drive[3];
    hal_bit_t *enable, *fault, *saturated;
    hal_s32_t *fault_cause;
    hal_u32_t *fk_iterations;
    hal_float_t *contour[3], *tracking[3];
    hal_float_t kp, ki, kd, contour_kp, contour_ki, precomp_kv, precomp_ki, max_command;
    rps3_gains applied; /* what the controller runs, SI */
    int was_enabled;
    int controller;     /* opened at load, closed at exit */
};

static struct rps3ccpm *instances[MAX_INSTANCES];
static int instance_count = 0;
static int comp_id = -1, kinematics = -1;

#define DEG (M_PI / 180.0)
/* HAL's mm and per-mm gains against the core's m and per-m ones. */
#define MM 1e-3
#define PER_MM 1e3

static rps3_gains gains_from_params(const struct rps3ccpm *self) {
    rps3_gains g;
    g.position[0] = self->kp * PER_MM;
    g.position[1] = self->ki * PER_MM;
    g.position[2] = self->kd * PER_MM;
    g.contour[0] = self->contour_kp * PER_MM;
    g.contour[1] = self->contour_ki * PER_MM;
    g.precompensation[0] = self->precomp_kv;
    g.precompensation[1] = self->precomp_ki;
    return g;
}

static void hold(struct rps3ccpm *self) {
    int i;
    for (i = 0; i < 3; i++) *self->drive[i] = 0.0;
}

static void raise_fault(struct rps3ccpm *self, int cause) {
    *self->fault = 1;
    *self->fault_cause = cause;
}

static void update(void *arg, long thread_period) {
    struct rps3ccpm *self = arg;
    rps3_legs cmd, fb;
    rps3_cycle out;
    rps3_gains g;
    int i;
    if (!*self->enable) {
        self->was_enabled = 0;
        *self->fault = 0;
        *self->fault_cause = 0;
        hold(self);
        return;
    }
    if (thread_period != period) {
        /* The controller's filters and differences are for period= only. */
        raise_fault(self, FAULT_CONFIGURATION);
        hold(self);
        return;
    }
    for (i = 0; i < 3; i++) {
        cmd.length[i] = *self->cmd[i] * MM;
        fb.length[i] = *self->fb[i] * MM;
    }
    if (!self->was_enabled) {
        int r = rps3_controller_reset(self->controller, fb, cmd);
        self->was_enabled = 1;
        if (r != RPS3_OK) raise_fault(self, RPS3_FAULT_MEASUREMENT);
    }
    g = gains_from_params(self);
    if (memcmp(&g, &self->applied, sizeof(g)) != 0) {
        if (rps3_controller_set_gains(self->controller, g) == RPS3_OK) {
            self->applied = g;
        } else {
            raise_fault(self, FAULT_CONFIGURATION);
        }
    }
    out = rps3_controller_cycle(self->controller, cmd, fb);
    if (out.status != RPS3_OK) {
        /* A cause the controller names, else the call itself failed. */
        raise_fault(self, out.fault > 0 ? out.fault : FAULT_CONFIGURATION);
    }
    for (i = 0; i < 3; i++) *self->drive[i] = out.command[i];
    *self->saturated = out.saturated != 0;
    *self->fk_iterations = out.fk_iterations;
    *self->contour[0] = out.contour_error[0] / MM;
    *self->contour[1] = out.contour_error[1] / DEG;
    *self->contour[2] = out.contour_error[2] / DEG;
    *self->tracking[0] = out.tracking_error[0] / MM;
    *self->tracking[1] = out.tracking_error[1] / DEG;
    *self->tracking[2] = out.tracking_error[2] / DEG;
}

static int make_pins(struct rps3ccpm *self, const char *name) {
    static const char axis[3] = {'z', 'a', 'b'};
    int i;
    for (i = 0; i < 3; i++) {
        if (hal_pin_float_newf(HAL_IN, &self->cmd[i], comp_id, "%s.joint.%d.pos-cmd", name, i) < 0 ||
            hal_pin_float_newf(HAL_IN, &self->fb[i], comp_id, "%s.joint.%d.pos-fb", name, i) < 0 ||
            hal_pin_float_newf(HAL_OUT, &self->drive[i], comp_id, "%s.joint.%d.drive", name, i) < 0 ||
            hal_pin_float_newf(HAL_OUT, &self->contour[i], comp_id, "%s.contour-error-%c", name, axis[i]) < 0 ||
            hal_pin_float_newf(HAL_OUT, &self->tracking[i], comp_id, "%s.tracking-error-%c", name, axis[i]) < 0)
            return -1;
    }
    if (hal_pin_bit_newf(HAL_IN, &self->enable, comp_id, "%s.enable", name) < 0 ||
        hal_pin_bit_newf(HAL_OUT, &self->fault, comp_id, "%s.fault", name) < 0 ||
        hal_pin_bit_newf(HAL_OUT, &self->saturated, comp_id, "%s.saturated", name) < 0 ||
        hal_pin_s32_newf(HAL_OUT, &self->fault_cause, comp_id, "%s.fault-cause", name) < 0 ||
        hal_pin_u32_newf(HAL_OUT, &self->fk_iterations, comp_id, "%s.fk-iterations", name) < 0)
        return -1;
    if (hal_param_float_newf(HAL_RW, &self->kp, comp_id, "%s.kp", name) < 0 ||
        hal_param_float_newf(HAL_RW, &self->ki, comp_id, "%s.ki", name) < 0 ||
        hal_param_float_newf(HAL_RW, &self->kd, comp_id, "%s.kd", name) < 0 ||
        hal_param_float_newf(HAL_RW, &self->contour_kp, comp_id, "%s.contour-kp", name) < 0 ||
        hal_param_float_newf(HAL_RW, &self->contour_ki, comp_id, "%s.contour-ki", name) < 0 ||
        hal_param_float_newf(HAL_RW, &self->precomp_kv, comp_id, "%s.precomp-kv", name) < 0 ||
        hal_param_float_newf(HAL_RW, &self->precomp_ki, comp_id, "%s.precomp-ki", name) < 0 ||
        hal_param_float_newf(HAL_RW, &self->max_command, comp_id, "%s.max-command", name) < 0)
        return -1;
    return 0;
}

/* The law code of `text` (NULL or empty: ccpm), or -1 after a message. */
static int law_code(const char *text) {
    if (!text || !text[0] || strcmp(text, "ccpm") == 0) return RPS3_LAW_CCPM;
    if (strcmp(text, "pid") == 0) return RPS3_LAW_PID;
    if (strcmp(text, "ccs") == 0) return RPS3_LAW_CCS;
    rtapi_print_msg(RTAPI_MSG_ERR, "rps3ccpm: law must be pid, ccs or ccpm, not '%s'\n", text);
    return -1;
}

/* One instance: its state, pins, parameters, function and controller. */
static int make_instance(int k, const char *name, int code) {
    struct rps3ccpm *self = hal_malloc(sizeof(*self));
    rps3_controller_config c;
    rps3_gains d;
    char funct[HAL_NAME_LEN + 1];
    if (!self) return -1;
    memset(self, 0, sizeof(*self));
    self->controller = -1;
    instances[k] = self;
    if (make_pins(self, name) < 0) return -1;
    d = rps3_thesis_gains(code);
    self->kp = d.position[0] / PER_MM;
    self->ki = d.position[1] / PER_MM;
    self->kd = d.position[2] / PER_MM;
    self->contour_kp = d.contour[0] / PER_MM;
    self->contour_ki = d.contour[1] / PER_MM;
    self->precomp_kv = d.precompensation[0];
    self->precomp_ki = d.precompensation[1];
    self->max_command = 1000.0;
    c.law = code;
    c.period = period * 1e-9;
    c.max_command = self->max_command;
    c.gains = gains_from_params(self);
    self->controller = rps3_controller_open(kinematics, c);
    if (self->controller < 0) {
        rtapi_print_msg(RTAPI_MSG_ERR, "rps3ccpm: %s: controller refused: %s\n", name,
                        rps3_status_message(self->controller));
        return -1;
    }
    self->applied = c.gains;
    rtapi_snprintf(funct, sizeof(funct), "%s.update", name);
    return hal_export_funct(funct, update, self, 1, 0, comp_id);
}

static void close_all(void) {
    int k;
    for (k = 0; k < MAX_INSTANCES; k++) {
        if (instances[k] && instances[k]->controller >= 0) {
            rps3_controller_close(instances[k]->controller);
            instances[k]->controller = -1;
        }
    }
    if (kinematics >= 0) rps3_kinematics_close(kinematics);
    kinematics = -1;
}

int rtapi_app_main(void) {
    int codes[MAX_INSTANCES], laws = 0, k;
    char generated[HAL_NAME_LEN + 1];
    int named = 0;
    while (named < MAX_INSTANCES && names[named] && names[named][0]) named++;
    if (named && count) {
        rtapi_print_msg(RTAPI_MSG_ERR, "rps3ccpm: give count= or names=, not both\n");
        return -EINVAL;
    }
    instance_count = named ? named : (count ? count : 1);
    if (instance_count < 1 || instance_count > MAX_INSTANCES) {
        rtapi_print_msg(RTAPI_MSG_ERR, "rps3ccpm: count must be 1..%d, not %d\n", MAX_INSTANCES, count);
        return -EINVAL;
    }
    if (period < 10000 || period > 100000000) {
        rtapi_print_msg(RTAPI_MSG_ERR, "rps3ccpm: period must be 10000..100000000 ns, not %d\n", period);
        return -EINVAL;
    }
    while (laws < MAX_INSTANCES && law[laws] && law[laws][0]) laws++;
    if (laws > 1 && laws != instance_count) {
        rtapi_print_msg(RTAPI_MSG_ERR, "rps3ccpm: law= gives %d laws for %d instances (give one, or one each)\n",
                        laws, instance_count);
        return -EINVAL;
    }
    for (k = 0; k < instance_count; k++) {
        codes[k] = law_code(laws > 1 ? law[k] : law[0]);
        if (codes[k] < 0) return -EINVAL;
    }
    kinematics = rps3_open_machine("rps3ccpm", model, base, platform, stroke, workspace);
    if (kinematics < 0) return -EINVAL;
    comp_id = hal_init("rps3ccpm");
    if (comp_id < 0) goto fail;
    for (k = 0; k < instance_count; k++) {
        const char *name = names[k];
        if (!named) {
            rtapi_snprintf(generated, sizeof(generated), "rps3ccpm.%d", k);
            name = generated;
        }
        if (make_instance(k, name, codes[k]) < 0) goto fail;
    }
    hal_ready(comp_id);
    return 0;
fail:
    close_all();
    if (comp_id >= 0) hal_exit(comp_id);
    return -EINVAL;
}

void rtapi_app_exit(void) {
    close_all();
    hal_exit(comp_id);
}

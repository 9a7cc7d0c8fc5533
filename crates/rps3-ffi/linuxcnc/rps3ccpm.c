/* rps3ccpm — rps3's contour controller as a realtime HAL component.
 *
 * Each instance closes the loop of one machine's three legs in the servo
 * thread: inputs the reference and the legs' feedback (mm); outputs the
 * drive commands in the drive's unit (output=). The law is rps3-core's:
 * pid (uncoupled, Fig. 4.16), ccs (Fig. 3.3) or ccpm (Fig. 3.4). The
 * reference is either the joint commands (joint.N.motor-pos-cmd, mm), whose
 * pose forward kinematics recovers — two periods behind the planner, after
 * motion's cubic interpolator — or the planner's world command itself
 * (axis.L.pos-cmd: z mm, a and b deg); its rate is the backward difference
 * (motion publishes positions only; see rps3-core's control::joint_fed).
 *
 * Module parameters (as LinuxCNC components take them):
 *   count=N (1..8, default 1: instances rps3ccpm.0 .. rps3ccpm.N-1) or
 *   names=a,b,... (instances named so; not with count);
 *   law=pid|ccs|ccpm, one for every instance or one per instance in order
 *   (default ccpm);
 *   reference=joint|world, the same way (default joint: the pos-cmd pins of
 *   the joints; world: the pose-cmd pins);
 *   output=control|position|velocity, the same way (default control):
 *     control — the identified leg model's control units (3.26), for rps3leg;
 *     position — each leg's position, mm: the planned leg length (the
 *       reference's inverse kinematics) plus the law's correction, for a
 *       position-mode drive (stepgen in position mode, a pulse card);
 *     velocity — mm/s: FF0·l + FF1·dl/dt + FF2·d²l/dt² of the planned leg
 *       length (backward differences, as LinuxCNC's pid) plus the law's
 *       correction, for a velocity-mode drive (pwmgen, stepgen velocity
 *       mode, an analog card);
 *     every mode then output-scale · command + output-offset, clamped to
 *     ±max-output (0: none);
 *   period=ns, the servo period the controllers are opened for at load
 *   (default 1000000; the realtime function never opens anything: run in
 *   a thread of another period, an instance faults with cause 6);
 *   model=thesis|exact and the machine as rps3kins takes it (base=,
 *   platform=, stroke=, workspace=, axes=, offsets=), shared by every instance.
 * Function per instance: NAME.update (floating point; after
 *   motion-controller and before the drives in the servo thread).
 * Pins (NAME.*):
 *   joint.N.pos-cmd, joint.N.pos-fb (float in, mm); pose-cmd-z (float in, mm),
 *   pose-cmd-a, pose-cmd-b (float in, deg); joint.N.drive (float out);
 *   enable (bit in: false holds the drives — a position output at the
 *   feedback, the others at 0; a rising edge resets the
 *   controller at rest at the feedback); fault (bit out, latched until
 *   enable falls: wire it to joint.N.amp-fault-in); fault-cause (s32 out,
 *   never negative: 0 none, 1 measurement, 2 forward kinematics, 3
 *   reference, 4 command — the controller's RPS3_FAULT_* — and 6
 *   configuration: a refused gain set, or a thread period other than period=);
 *   saturated (bit out); fk-iterations (u32 out); contour-error-z (mm),
 *   contour-error-a, contour-error-b (deg), tracking-error-z/a/b (float out).
 * Parameters (RW, per instance):
 *   kp, ki, kd (leg PID), contour-kp, contour-ki (CCS, CCPM), per mm of leg
 *   error (per mm·s, per mm/s) in the output mode's unit: control — control
 *   units, as the thesis prints them (defaults: Table 3.1 for the law), the
 *   core's SI gains (per m) are these × 1000; position — mm of correction
 *   (dimensionless, the core's SI gains are these), velocity — mm/s (1/s,
 *   the same), both defaulting to 0 (the planned leg alone: tune them for
 *   the drive). precomp-kv (1/s), precomp-ki (1/s²) (CCPM): the same in
 *   every unit. max-command: the law's own clamp, in the mode's unit (mm,
 *   mm/s or control units), before the feed-forward. ff0 (1/s), ff1, ff2
 *   (s) (velocity; default 0, 1, 0); deadband (mm, LinuxCNC pid's: errors
 *   within it count as zero, beyond it that much less; on the leg position
 *   error, not on the contour terms); output-scale (drive units per mm,
 *   mm/s or control unit; default 1), output-offset, max-output (drive
 *   units; default 0, 0).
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
static char *reference[MAX_INSTANCES];
RTAPI_MP_ARRAY_STRING(reference, MAX_INSTANCES, "reference joint or world: one for all or one per instance");
static char *output[MAX_INSTANCES];
RTAPI_MP_ARRAY_STRING(output, MAX_INSTANCES, "output control, position or velocity: one for all or one per instance");
static int period = 1000000;
RTAPI_MP_INT(period, "servo period the controllers are opened for, ns");
RPS3_MACHINE_PARAMETERS;

struct rps3ccpm {
    hal_float_t *cmd[3], *fb[3], *drive[3], *pose_cmd[3];
    hal_bit_t *enable, *fault, *saturated;
    hal_s32_t *fault_cause;
    hal_u32_t *fk_iterations;
    hal_float_t *contour[3], *tracking[3];
    hal_float_t kp, ki, kd, contour_kp, contour_ki, precomp_kv, precomp_ki, max_command;
    hal_float_t ff[3], deadband, output_scale, output_offset, max_output;
    int mode;           /* RPS3_OUTPUT_* */
    rps3_gains applied; /* what the controller runs, SI */
    rps3_drive drive_si; /* the drive interface it runs, SI */
    int was_enabled;
    int world;          /* fed the pose-cmd pins, not the joints' */
    int controller;     /* opened at load, closed at exit */
};

static struct rps3ccpm *instances[MAX_INSTANCES];
static int instance_count = 0;
static int comp_id = -1, kinematics = -1;

#define DEG (M_PI / 180.0)
/* HAL's mm and per-mm gains against the core's m and per-m ones. */
#define MM 1e-3
#define PER_MM 1e3

/* The HAL gains per mm in the mode's unit against the core's per m:
 * control units per mm × 1000; mm per mm and (mm/s) per mm are the core's
 * m per m and (m/s) per m. */
static double gain_si(const struct rps3ccpm *self) {
    return self->mode == RPS3_OUTPUT_CONTROL ? PER_MM : 1.0;
}

static rps3_gains gains_from_params(const struct rps3ccpm *self) {
    rps3_gains g;
    double k = gain_si(self);
    g.position[0] = self->kp * k;
    g.position[1] = self->ki * k;
    g.position[2] = self->kd * k;
    g.contour[0] = self->contour_kp * k;
    g.contour[1] = self->contour_ki * k;
    g.precompensation[0] = self->precomp_kv;
    g.precompensation[1] = self->precomp_ki;
    return g;
}

/* The drive interface in SI: a drive unit per mm (per mm/s) is 1000 per m (per m/s). */
static rps3_drive drive_from_params(const struct rps3ccpm *self) {
    rps3_drive d;
    int i;
    memset(&d, 0, sizeof(d)); /* padding too: the struct is compared whole */
    d.mode = self->mode;
    for (i = 0; i < 3; i++) d.feedforward[i] = self->ff[i];
    d.deadband = self->deadband * MM;
    d.scale = self->mode == RPS3_OUTPUT_CONTROL ? self->output_scale : self->output_scale * PER_MM;
    d.offset = self->output_offset;
    d.max_output = self->max_output;
    return d;
}

/* Disabled: a position-mode drive is held where its leg is (the feedback
 * in the drive's unit, so that enabling the drive makes no jump); the
 * others are held at 0 (no motion). */
static void hold(struct rps3ccpm *self) {
    int i;
    for (i = 0; i < 3; i++) {
        double out = 0.0;
        if (self->mode == RPS3_OUTPUT_POSITION) {
            out = self->output_scale * *self->fb[i] + self->output_offset;
            if (self->max_output > 0.0) {
                if (out > self->max_output) out = self->max_output;
                if (out < -self->max_output) out = -self->max_output;
            }
        }
        *self->drive[i] = out;
    }
}

static void raise_fault(struct rps3ccpm *self, int cause) {
    *self->fault = 1;
    *self->fault_cause = cause;
}

static void update(void *arg, long thread_period) {
    struct rps3ccpm *self = arg;
    rps3_legs cmd, fb;
    rps3_pose pose;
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
    pose.z = *self->pose_cmd[0] * MM;
    pose.alpha = *self->pose_cmd[1] * DEG;
    pose.beta = *self->pose_cmd[2] * DEG;
    if (!self->was_enabled) {
        int r = self->world ? rps3_controller_reset_pose(self->controller, fb, pose)
                            : rps3_controller_reset(self->controller, fb, cmd);
        self->was_enabled = 1;
        if (r != RPS3_OK) raise_fault(self, RPS3_FAULT_MEASUREMENT);
    }
    {
        rps3_drive d = drive_from_params(self);
        if (memcmp(&d, &self->drive_si, sizeof(d)) != 0) {
            if (rps3_controller_set_drive(self->controller, d) == RPS3_OK) {
                self->drive_si = d;
                memset(&self->applied, 0xff, sizeof(self->applied)); /* gains again, in the new unit */
            } else {
                raise_fault(self, FAULT_CONFIGURATION);
            }
        }
    }
    g = gains_from_params(self);
    if (memcmp(&g, &self->applied, sizeof(g)) != 0) {
        if (rps3_controller_set_gains(self->controller, g) == RPS3_OK) {
            self->applied = g;
        } else {
            raise_fault(self, FAULT_CONFIGURATION);
        }
    }
    out = self->world ? rps3_controller_cycle_pose(self->controller, pose, fb)
                      : rps3_controller_cycle(self->controller, cmd, fb);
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
            hal_pin_float_newf(HAL_OUT, &self->tracking[i], comp_id, "%s.tracking-error-%c", name, axis[i]) < 0 ||
            hal_pin_float_newf(HAL_IN, &self->pose_cmd[i], comp_id, "%s.pose-cmd-%c", name, axis[i]) < 0)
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
        hal_param_float_newf(HAL_RW, &self->max_command, comp_id, "%s.max-command", name) < 0 ||
        hal_param_float_newf(HAL_RW, &self->ff[0], comp_id, "%s.ff0", name) < 0 ||
        hal_param_float_newf(HAL_RW, &self->ff[1], comp_id, "%s.ff1", name) < 0 ||
        hal_param_float_newf(HAL_RW, &self->ff[2], comp_id, "%s.ff2", name) < 0 ||
        hal_param_float_newf(HAL_RW, &self->deadband, comp_id, "%s.deadband", name) < 0 ||
        hal_param_float_newf(HAL_RW, &self->output_scale, comp_id, "%s.output-scale", name) < 0 ||
        hal_param_float_newf(HAL_RW, &self->output_offset, comp_id, "%s.output-offset", name) < 0 ||
        hal_param_float_newf(HAL_RW, &self->max_output, comp_id, "%s.max-output", name) < 0)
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

/* 1 for world, 0 for joint (NULL or empty: joint), -1 after a message. */
static int reference_code(const char *text) {
    if (!text || !text[0] || strcmp(text, "joint") == 0) return 0;
    if (strcmp(text, "world") == 0) return 1;
    rtapi_print_msg(RTAPI_MSG_ERR, "rps3ccpm: reference must be joint or world, not '%s'\n", text);
    return -1;
}

/* How many entries an array parameter was given (up to the first empty). */
static int given(char **values) {
    int n = 0;
    while (n < MAX_INSTANCES && values[n] && values[n][0]) n++;
    return n;
}

/* The RPS3_OUTPUT_* of `text` (NULL or empty: control), -1 after a message. */
static int output_code(const char *text) {
    if (!text || !text[0] || strcmp(text, "control") == 0) return RPS3_OUTPUT_CONTROL;
    if (strcmp(text, "position") == 0) return RPS3_OUTPUT_POSITION;
    if (strcmp(text, "velocity") == 0) return RPS3_OUTPUT_VELOCITY;
    rtapi_print_msg(RTAPI_MSG_ERR, "rps3ccpm: output must be control, position or velocity, not '%s'\n", text);
    return -1;
}

/* One instance: its state, pins, parameters, function and controller. */
static int make_instance(int k, const char *name, int code, int world, int mode) {
    struct rps3ccpm *self = hal_malloc(sizeof(*self));
    rps3_controller_config c;
    rps3_gains d;
    char funct[HAL_NAME_LEN + 1];
    if (!self) return -1;
    memset(self, 0, sizeof(*self));
    self->controller = -1;
    self->world = world;
    self->mode = mode;
    instances[k] = self;
    if (make_pins(self, name) < 0) return -1;
    if (mode == RPS3_OUTPUT_CONTROL) {
        d = rps3_thesis_gains(code);
        self->kp = d.position[0] / PER_MM;
        self->ki = d.position[1] / PER_MM;
        self->kd = d.position[2] / PER_MM;
        self->contour_kp = d.contour[0] / PER_MM;
        self->contour_ki = d.contour[1] / PER_MM;
        self->precomp_kv = d.precompensation[0];
        self->precomp_ki = d.precompensation[1];
    }
    self->max_command = 1000.0;
    self->ff[1] = 1.0;
    self->output_scale = 1.0;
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
    self->drive_si = drive_from_params(self);
    if (rps3_controller_set_drive(self->controller, self->drive_si) != RPS3_OK) {
        rtapi_print_msg(RTAPI_MSG_ERR, "rps3ccpm: %s: output settings refused\n", name);
        return -1;
    }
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
    int codes[MAX_INSTANCES], worlds[MAX_INSTANCES], modes[MAX_INSTANCES], laws, references, outputs, k;
    char generated[HAL_NAME_LEN + 1];
    int named = given(names);
    if (rps3_check_abi("rps3ccpm") < 0) return -EINVAL;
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
    laws = given(law);
    references = given(reference);
    outputs = given(output);
    if ((laws > 1 && laws != instance_count) || (references > 1 && references != instance_count) ||
        (outputs > 1 && outputs != instance_count)) {
        rtapi_print_msg(RTAPI_MSG_ERR,
                        "rps3ccpm: law= gives %d laws, reference= %d references, output= %d outputs for %d "
                        "instances (give one, or one each)\n", laws, references, outputs, instance_count);
        return -EINVAL;
    }
    for (k = 0; k < instance_count; k++) {
        codes[k] = law_code(laws > 1 ? law[k] : law[0]);
        worlds[k] = reference_code(references > 1 ? reference[k] : reference[0]);
        modes[k] = output_code(outputs > 1 ? output[k] : output[0]);
        if (codes[k] < 0 || worlds[k] < 0 || modes[k] < 0) return -EINVAL;
    }
    kinematics = rps3_open_machine("rps3ccpm", model, base, platform, stroke, workspace, axes, offsets);
    if (kinematics < 0) return -EINVAL;
    comp_id = hal_init("rps3ccpm");
    if (comp_id < 0) goto fail;
    for (k = 0; k < instance_count; k++) {
        const char *name = names[k];
        if (!named) {
            rtapi_snprintf(generated, sizeof(generated), "rps3ccpm.%d", k);
            name = generated;
        }
        if (make_instance(k, name, codes[k], worlds[k], modes[k]) < 0) goto fail;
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

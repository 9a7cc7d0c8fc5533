/* rps3.h — C ABI of rps3-core and rps3-sim (crates/rps3-ffi): 3RPS kinematics, the
 * position controller cycle (PID, CCS, CCPM) and the identified leg model.
 *
 * Units are SI: m, rad, s. Poses are q = (z, alpha, beta), platform centre
 * at (0, 0, z), orientation R_y(beta) R_x(alpha); legs 1, 2, 3 at -90, 30,
 * 150 degrees.
 *
 * Every function is total: it returns RPS3_OK (0) or a negative RPS3_E_*
 * status (in the result struct where there is one), never crashes on bad
 * input and never allocates or blocks. State lives in fixed pools addressed
 * by integer handles. A singular or divergent forward solve is an error,
 * never a pose reported as a success.
 *
 * Link with librps3_ffi.a built by `cargo build -p rps3-ffi --release
 * --features c-host --config 'profile.release.panic="abort"'` (make linuxcnc).
 * Keep in step with crates/rps3-ffi/src; rps3_abi_version() and
 * rps3_abi_sizes() let a host check. ABI 2 (from 1): rps3_drive and
 * rps3_controller_set_drive, rps3_controller_reset_pose and
 * rps3_controller_cycle_pose, rps3_velocity_legs_open and
 * rps3_position_legs_open, the drive member of
 * rps3_abi_sizes_t (a host
 * built against ABI 1 must be rebuilt), the RPS3_*_SLOTS pool sizes.
 * ABI 3 (from 2): rps3_geometry's revolute_axes and leg_offsets (a
 * calibrated machine); leg values crossing the ABI (rps3_inverse,
 * rps3_forward, the controller's measured and commanded legs and its
 * position output) are readings, the joint-to-joint lengths less
 * leg_offsets (the same while the offsets are zero).
 */
#ifndef RPS3_H
#define RPS3_H

#include <stdint.h>

#define RPS3_ABI_VERSION 3

#ifdef __cplusplus
extern "C" {
#endif

/* Status codes. */
#define RPS3_OK 0
#define RPS3_E_INVALID (-1)       /* argument or setting invalid / out of scale */
#define RPS3_E_LIMIT (-2)         /* outside the stroke or workspace */
#define RPS3_E_SINGULAR (-3)      /* singular Jacobian */
#define RPS3_E_NOT_CONVERGED (-4) /* forward kinematics diverged or hit its cap */
#define RPS3_E_HANDLE (-5)        /* no such handle */
#define RPS3_E_FULL (-6)          /* no free handle */
#define RPS3_E_BUSY (-7)          /* handle in use by another thread */
#define RPS3_E_FAULT (-8)         /* controller in its fault state (safe stop) */

/* Handles each pool holds open at once (rps3ccpm allows as many instances). */
#define RPS3_KINEMATICS_SLOTS 8
#define RPS3_CONTROLLER_SLOTS 8
#define RPS3_LEG_SLOTS 8

/* Kinematic models. */
#define RPS3_MODEL_THESIS 0
#define RPS3_MODEL_EXACT 1

/* Position laws. */
#define RPS3_LAW_PID 0
#define RPS3_LAW_CCS 1
#define RPS3_LAW_CCPM 2

/* Fault causes (rps3_cycle.fault). */
#define RPS3_FAULT_NONE 0
#define RPS3_FAULT_MEASUREMENT 1
#define RPS3_FAULT_FORWARD_KINEMATICS 2
#define RPS3_FAULT_REFERENCE 3
#define RPS3_FAULT_COMMAND 4
#define RPS3_FAULT_PLANT 5 /* a simulated plant's; no controller cycle gives it */

typedef struct {
    double base_joints[3][3];     /* b_i in base coordinates, m: [leg][xyz] */
    double platform_joints[3][3]; /* a_i in platform coordinates, m */
    double stroke[2];             /* leg stroke [min, max], m */
    double z[2];                  /* workspace z range, m */
    double alpha[2];              /* workspace alpha range, rad */
    double beta[2];               /* workspace beta range, rad */
    double revolute_axes[3][3];   /* base revolute axes u_i, unit: [leg][xyz] (ABI 3) */
    double leg_offsets[3];        /* m: length = reading + offset; joint values are readings (ABI 3) */
} rps3_geometry;

typedef struct { double z, alpha, beta; } rps3_pose;
typedef struct { double length[3]; } rps3_legs;
typedef struct { double v[3]; } rps3_vector;

typedef struct { int32_t status; rps3_legs legs; } rps3_inverse_result;

typedef struct {
    double tolerance;        /* length residual norm to stop at, m (1e-14) */
    uint32_t max_iterations; /* 8 warm in a servo cycle, 120 cold */
    int32_t check_stroke;    /* non-zero: refuse lengths outside the stroke */
} rps3_forward_options;

typedef struct {
    int32_t status;      /* RPS3_OK or an error; pose zero on error */
    uint32_t iterations; /* Newton steps taken */
    double residual;     /* final length residual norm, m */
    rps3_pose pose;
} rps3_forward_result;

typedef struct { int32_t status; double j[3][3]; /* [leg][z, alpha, beta] */ } rps3_jacobian_result;

typedef struct {
    double position[3];        /* leg PID kp, ki, kd: drive mode's unit per m (control units by default) */
    double contour[2];         /* leg contour PI kp, ki (CCS, CCPM) */
    double precompensation[2]; /* CCPM K_v (1/s), K_i (1/s^2) */
} rps3_gains;

typedef struct {
    int32_t law;        /* RPS3_LAW_* */
    double period;      /* control period, s */
    double max_command; /* clamp of each drive command, control units */
    rps3_gains gains;
} rps3_controller_config;

/* How the command reaches the drive (rps3_controller_set_drive). The gains
 * and max_command are in the mode's unit per m of leg error: control units
 * (CONTROL), m (POSITION), m/s (VELOCITY). Command: CONTROL u / (m per
 * control unit); POSITION l_d + u (planned leg length plus the correction);
 * VELOCITY FF0 l_d + FF1 dl_d/dt + FF2 d2l_d/dt2 + u (backward differences,
 * as LinuxCNC's pid). Then scale * command + offset, clamped to +-max_output
 * (0: none). */
#define RPS3_OUTPUT_CONTROL 0
#define RPS3_OUTPUT_POSITION 1
#define RPS3_OUTPUT_VELOCITY 2
typedef struct {
    int32_t mode;          /* RPS3_OUTPUT_* */
    double feedforward[3]; /* FF0 (1/s), FF1, FF2 (s): velocity mode */
    double deadband;       /* leg error deadband, m (pid's: beyond it, that much less) */
    double scale;          /* drive units per m, m/s or control unit */
    double offset;         /* drive units */
    double max_output;     /* drive units, 0: no clamp */
} rps3_drive;

typedef struct {
    int32_t status;         /* RPS3_OK, RPS3_E_FAULT (safe stop), or a call error */
    int32_t fault;          /* RPS3_FAULT_* */
    int32_t saturated;      /* a limit acted this cycle */
    uint32_t fk_iterations; /* of the pose estimate */
    double command[3];      /* drive commands in the drive's unit (finite, clamped) */
    rps3_pose reference;    /* q_d recovered from the joint commands */
    rps3_pose pose;         /* estimated from the measurement */
    double tracking_error[3]; /* q_d - q_a: m, rad */
    double contour_error[3];  /* (3.13): m, rad */
    double leg_error[3];      /* IK(q_d) - L, m */
} rps3_cycle;

typedef struct { int32_t status; rps3_legs legs; } rps3_leg_state;

typedef struct {
    uint32_t geometry, forward, jacobian, controller_config, cycle, leg_state, drive;
} rps3_abi_sizes_t;

/* The library's sizeof of each struct (compare with the host's). */
rps3_abi_sizes_t rps3_abi_sizes(void);
uint32_t rps3_abi_version(void); /* RPS3_ABI_VERSION of the library */
/* A static NUL-terminated message for a status code. */
const char *rps3_status_message(int32_t status);

/* Kinematics. */
rps3_geometry rps3_thesis_geometry(void);
int32_t rps3_kinematics_open(rps3_geometry geometry, int32_t model);
int32_t rps3_kinematics_close(int32_t handle);
/* The machine's home pose (zero for a handle not open). */
rps3_pose rps3_kinematics_home(int32_t handle);
/* Leg lengths of q (no stroke/workspace check: the host checks its limits). */
rps3_inverse_result rps3_inverse(int32_t handle, rps3_pose q);
/* Pose of the leg lengths by Newton-Raphson from guess (warm start). */
rps3_forward_result rps3_forward(int32_t handle, rps3_legs legs, rps3_pose guess,
                                 rps3_forward_options options);
/* Exact length Jacobian dl/dq at q. */
rps3_jacobian_result rps3_jacobian(int32_t handle, rps3_pose q);

/* Controller: fed joint commands and measurements each period. */
rps3_gains rps3_thesis_gains(int32_t law); /* Table 3.1 (trajectory 2), SI */
int32_t rps3_controller_open(int32_t kinematics, rps3_controller_config config);
int32_t rps3_controller_reset(int32_t handle, rps3_legs measured, rps3_legs commanded);
int32_t rps3_controller_set_gains(int32_t handle, rps3_gains gains);
int32_t rps3_controller_set_drive(int32_t handle, rps3_drive drive);
rps3_cycle rps3_controller_cycle(int32_t handle, rps3_legs commanded, rps3_legs measured);
/* Fed the commanded pose itself (a planner's world command, m and rad)
 * instead of joint commands: no forward kinematics, the rate by backward
 * difference; a non-finite pose faults the controller (reference). */
int32_t rps3_controller_reset_pose(int32_t handle, rps3_legs measured, rps3_pose commanded);
rps3_cycle rps3_controller_cycle_pose(int32_t handle, rps3_pose commanded, rps3_legs measured);
int32_t rps3_controller_close(int32_t handle);

/* The identified leg model (3.26), three legs, zero-order hold at period. */
int32_t rps3_legs_open(double period, rps3_legs start, rps3_vector slowdown);
/* Velocity-mode drives: each leg's first-order velocity loop (time constant,
 * s), velocity limit (m/s); rps3_legs_step then takes leg velocities, m/s. */
int32_t rps3_velocity_legs_open(double period, rps3_legs start, rps3_vector time_constant,
                                double max_velocity);
/* Position-mode drives (the rig's: pure delay, s; second-order position
 * loop, rad/s and damping ratio, per leg) fed a step count: rps3_legs_step
 * then takes each leg's commanded position, m from start, in whole steps
 * of step m, each period's new steps spread evenly over the period. */
int32_t rps3_position_legs_open(double period, rps3_legs start, rps3_vector delay,
                                rps3_vector frequency, rps3_vector damping, double step);
rps3_leg_state rps3_legs_step(int32_t handle, rps3_vector command);
rps3_leg_state rps3_legs_lengths(int32_t handle);
int32_t rps3_legs_close(int32_t handle);

#ifdef __cplusplus
}
#endif

#endif /* RPS3_H */

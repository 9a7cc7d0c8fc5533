/* rps3kins — LinuxCNC kinematics module for the 3RPS machine, on rps3-core.
 *
 * Coordinates Z A B (Z in machine units, mm; A, B in degrees, as LinuxCNC
 * passes them); joints 0, 1, 2 = lengths of legs 1, 2, 3 in mm.
 * KINEMATICS_BOTH: inverse kinematics (2.5)-(2.6) in closed form; forward
 * kinematics by Newton-Raphson (2.21)-(2.26) warm-started from the last
 * solution. A singular or divergent forward solve returns an error and sets
 * the fault pin: the world position is left as it was, never overwritten
 * with the last iterate (genhexkins reports that as success).
 *
 * Module parameters (numbers as strings, SI units of the machine file):
 *   model=thesis|exact        kinematic model (default thesis)
 *   base=x1,y1,z1,...,z3      base joints b_i, m (default: the thesis machine)
 *   platform=x1,...,z3        platform joints a_i, m
 *   stroke=min,max            leg stroke, m
 *   workspace=zmin,zmax,amin,amax,bmin,bmax   m, rad
 *   axes=u1x,...,u3z          revolute axes u_i, unit (default: tangent)
 *   offsets=o1,o2,o3          leg offsets, m: leg length = joint + offset
 *                             (default 0; zero where HOME_OFFSET already
 *                             makes each joint position its leg length)
 * Pins (rps3kins.*): fk-iterations (s32), fk-residual (float, mm),
 *   fk-fault (bit, the last forward solve failed), fk-failures (u32),
 *   ik-failures (u32), fk-max-iterations (u32 in, default 30).
 */
#include "rtapi.h"
#include "rtapi_app.h"
#include "hal.h"
#include "kinematics.h"
#include "rps3.h"
#include "rps3hal.h"

MODULE_LICENSE("Dual MIT/GPL");
MODULE_AUTHOR("rps3");
MODULE_DESCRIPTION("3RPS kinematics (Z A B) on rps3-core");

RPS3_MACHINE_PARAMETERS;

struct rps3kins_pins {
    hal_s32_t *fk_iterations;
    hal_float_t *fk_residual;
    hal_bit_t *fk_fault;
    hal_u32_t *fk_failures;
    hal_u32_t *ik_failures;
    hal_u32_t *fk_max_iterations;
};

static struct rps3kins_pins *pins;
static int comp_id = -1;
static int handle = -1;
static rps3_pose last; /* the warm start: the last solution */

#define DEG (M_PI / 180.0)

int kinematicsForward(const double *joint, EmcPose *world,
                      const KINEMATICS_FORWARD_FLAGS *fflags,
                      KINEMATICS_INVERSE_FLAGS *iflags) {
    rps3_legs legs = {{joint[0] * 1e-3, joint[1] * 1e-3, joint[2] * 1e-3}};
    rps3_forward_options options = {1e-14, *pins->fk_max_iterations, 0};
    rps3_forward_result r;
    (void)fflags;
    (void)iflags;
    r = rps3_forward(handle, legs, last, options);
    *pins->fk_iterations = (hal_s32_t)r.iterations;
    if (r.status != RPS3_OK) {
        *pins->fk_fault = 1;
        *pins->fk_failures += 1;
        return -1;
    }
    *pins->fk_fault = 0;
    *pins->fk_residual = r.residual * 1e3;
    last = r.pose;
    world->tran.x = 0.0;
    world->tran.y = 0.0;
    world->tran.z = r.pose.z * 1e3;
    world->a = r.pose.alpha / DEG;
    world->b = r.pose.beta / DEG;
    world->c = 0.0;
    world->u = world->v = world->w = 0.0;
    return 0;
}

int kinematicsInverse(const EmcPose *world, double *joint,
                      const KINEMATICS_INVERSE_FLAGS *iflags,
                      KINEMATICS_FORWARD_FLAGS *fflags) {
    rps3_pose q = {world->tran.z * 1e-3, world->a * DEG, world->b * DEG};
    rps3_inverse_result r = rps3_inverse(handle, q);
    (void)iflags;
    (void)fflags;
    if (r.status != RPS3_OK) {
        *pins->ik_failures += 1;
        return -1;
    }
    joint[0] = r.legs.length[0] * 1e3;
    joint[1] = r.legs.length[1] * 1e3;
    joint[2] = r.legs.length[2] * 1e3;
    return 0;
}

int kinematicsHome(EmcPose *world, double *joint, KINEMATICS_FORWARD_FLAGS *fflags,
                   KINEMATICS_INVERSE_FLAGS *iflags) {
    *fflags = 0;
    *iflags = 0;
    return kinematicsForward(joint, world, fflags, iflags);
}

KINEMATICS_TYPE kinematicsType(void) { return KINEMATICS_BOTH; }

KINS_NOT_SWITCHABLE
EXPORT_SYMBOL(kinematicsType);
EXPORT_SYMBOL(kinematicsForward);
EXPORT_SYMBOL(kinematicsInverse);
EXPORT_SYMBOL(kinematicsHome);

int rtapi_app_main(void) {
    int res;
    if (rps3_check_abi("rps3kins") < 0) return -EINVAL;
    handle = rps3_open_machine("rps3kins", model, base, platform, stroke, workspace, axes, offsets);
    if (handle < 0) return -EINVAL;
    last = rps3_kinematics_home(handle);
    comp_id = hal_init("rps3kins");
    if (comp_id < 0) goto fail;
    pins = hal_malloc(sizeof(*pins));
    if (!pins) goto fail;
    if ((res = hal_pin_s32_newf(HAL_OUT, &pins->fk_iterations, comp_id, "rps3kins.fk-iterations")) < 0 ||
        (res = hal_pin_float_newf(HAL_OUT, &pins->fk_residual, comp_id, "rps3kins.fk-residual")) < 0 ||
        (res = hal_pin_bit_newf(HAL_OUT, &pins->fk_fault, comp_id, "rps3kins.fk-fault")) < 0 ||
        (res = hal_pin_u32_newf(HAL_OUT, &pins->fk_failures, comp_id, "rps3kins.fk-failures")) < 0 ||
        (res = hal_pin_u32_newf(HAL_OUT, &pins->ik_failures, comp_id, "rps3kins.ik-failures")) < 0 ||
        (res = hal_pin_u32_newf(HAL_IN, &pins->fk_max_iterations, comp_id, "rps3kins.fk-max-iterations")) < 0)
        goto fail;
    *pins->fk_max_iterations = 30;
    hal_ready(comp_id);
    rtapi_print_msg(RTAPI_MSG_INFO, "rps3kins: %s model ready\n", model);
    return 0;
fail:
    if (comp_id >= 0) hal_exit(comp_id);
    rps3_kinematics_close(handle);
    return -EINVAL;
}

void rtapi_app_exit(void) {
    hal_exit(comp_id);
    rps3_kinematics_close(handle);
}

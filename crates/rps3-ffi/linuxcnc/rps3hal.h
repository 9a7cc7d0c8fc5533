/* rps3hal.h — what rps3's LinuxCNC modules share: the ABI check at load
 * and reading numbers from module parameters. RTAPI has no floating-point module parameters, so
 * numbers travel as strings (loadrt rps3kins base=0.1,0.2,...), written by
 * `rps3 linuxcnc` from the machine description file with Python's repr
 * (shortest round-trip) and read back here exactly with strtod. */
#ifndef RPS3HAL_H
#define RPS3HAL_H

#include "rtapi.h"
#include "rps3.h"
#include <stdlib.h> /* strtod: uspace modules run in a userspace process */
#include <math.h>
#include <string.h>

/* The library linked in must implement the ABI this module was compiled
 * against (rps3.h's RPS3_ABI_VERSION): 0, or -1 after a message naming both. */
static inline int rps3_check_abi(const char *module) {
    uint32_t library = rps3_abi_version();
    if (library != RPS3_ABI_VERSION) {
        rtapi_print_msg(RTAPI_MSG_ERR, "%s: librps3_ffi implements C ABI %u, this module was built for %u\n",
                        module, (unsigned)library, (unsigned)RPS3_ABI_VERSION);
        return -1;
    }
    return 0;
}

/* Parse `n` numbers from `strings` (NULL entries: parameter not given).
 * Returns 1 when none was given (keep the default), 0 when all n were
 * given and finite, -1 (with a message naming `name`) otherwise. */
static inline int rps3_parse_numbers(const char *module, const char *name, char **strings,
                              int n, double *out) {
    int given = 0, i;
    for (i = 0; i < n; i++) {
        if (strings[i] && strings[i][0]) given++;
    }
    if (given == 0) return 1;
    if (given != n) {
        rtapi_print_msg(RTAPI_MSG_ERR, "%s: %s needs %d numbers, got %d\n", module,
                        name, n, given);
        return -1;
    }
    for (i = 0; i < n; i++) {
        char *end = NULL;
        double x = strtod(strings[i], &end);
        if (end == strings[i] || *end != '\0' || !isfinite(x)) {
            rtapi_print_msg(RTAPI_MSG_ERR, "%s: %s[%d] = '%s' is not a finite number\n",
                            module, name, i, strings[i]);
            return -1;
        }
        out[i] = x;
    }
    return 0;
}

/* The machine as module parameters, the same in every module that needs it
 * (SI numbers of the machine description file; absent: the thesis machine). */
#define RPS3_MACHINE_PARAMETERS                                                  \
    static char *model = "thesis";                                               \
    RTAPI_MP_STRING(model, "kinematic model: thesis or exact");                  \
    static char *base[9];                                                        \
    RTAPI_MP_ARRAY_STRING(base, 9, "base joints b_i, m (9 numbers)");            \
    static char *platform[9];                                                    \
    RTAPI_MP_ARRAY_STRING(platform, 9, "platform joints a_i, m (9 numbers)");    \
    static char *stroke[2];                                                      \
    RTAPI_MP_ARRAY_STRING(stroke, 2, "leg stroke min,max, m");                   \
    static char *workspace[6];                                                   \
    RTAPI_MP_ARRAY_STRING(workspace, 6, "workspace z, alpha, beta ranges, m and rad"); \
    static char *axes[9];                                                        \
    RTAPI_MP_ARRAY_STRING(axes, 9, "revolute axes u_i, unit (9 numbers; default tangent)"); \
    static char *offsets[3];                                                     \
    RTAPI_MP_ARRAY_STRING(offsets, 3, "leg offsets, m: length = joint + offset (default 0)")

/* Open rps3 kinematics for the machine those parameters describe: a handle
 * (>= 0), or a negative value after a message naming what was refused. */
static inline int rps3_open_machine(const char *module, const char *model, char **base, char **platform,
                             char **stroke, char **workspace, char **axes, char **offsets) {
    rps3_geometry g = rps3_thesis_geometry();
    double ws[6];
    int m, r, handle, i;
    if (strcmp(model, "thesis") == 0) {
        m = RPS3_MODEL_THESIS;
    } else if (strcmp(model, "exact") == 0) {
        m = RPS3_MODEL_EXACT;
    } else {
        rtapi_print_msg(RTAPI_MSG_ERR, "%s: model must be thesis or exact, not '%s'\n", module, model);
        return -1;
    }
    if (rps3_parse_numbers(module, "base", base, 9, &g.base_joints[0][0]) < 0 ||
        rps3_parse_numbers(module, "platform", platform, 9, &g.platform_joints[0][0]) < 0 ||
        rps3_parse_numbers(module, "stroke", stroke, 2, g.stroke) < 0)
        return -1;
    r = rps3_parse_numbers(module, "workspace", workspace, 6, ws);
    if (r < 0) return -1;
    if (r == 0) {
        g.z[0] = ws[0]; g.z[1] = ws[1];
        g.alpha[0] = ws[2]; g.alpha[1] = ws[3];
        g.beta[0] = ws[4]; g.beta[1] = ws[5];
    }
    /* Without axes=, tangent to the base circle at the joints given. */
    r = rps3_parse_numbers(module, "axes", axes, 9, &g.revolute_axes[0][0]);
    if (r < 0) return -1;
    if (r != 0) {
        for (i = 0; i < 3; i++) {
            double x = g.base_joints[i][0], y = g.base_joints[i][1], n = sqrt(x * x + y * y);
            g.revolute_axes[i][0] = n > 0 ? -y / n : 0;
            g.revolute_axes[i][1] = n > 0 ? x / n : 0;
            g.revolute_axes[i][2] = 0;
        }
    }
    if (rps3_parse_numbers(module, "offsets", offsets, 3, g.leg_offsets) < 0)
        return -1;
    handle = rps3_kinematics_open(g, m);
    if (handle < 0)
        rtapi_print_msg(RTAPI_MSG_ERR, "%s: machine refused: %s\n", module, rps3_status_message(handle));
    return handle;
}

#endif

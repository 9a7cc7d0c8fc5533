/* rps3hal.h — what rps3's LinuxCNC modules share: reading numbers from
 * module parameters. RTAPI has no floating-point module parameters, so
 * numbers travel as strings (loadrt rps3kins base=0.1,0.2,...), written by
 * `rps3 linuxcnc` from the machine description file with Python's repr
 * (shortest round-trip) and read back here exactly with strtod. */
#ifndef RPS3HAL_H
#define RPS3HAL_H

#include "rtapi.h"
#include <stdlib.h> /* strtod: uspace modules run in a userspace process */
#include <math.h>
#include <string.h>

/* Parse `n` numbers from `strings` (NULL entries: parameter not given).
 * Returns 1 when none was given (keep the default), 0 when all n were
 * given and finite, -1 (with a message naming `name`) otherwise. */
static int rps3_parse_numbers(const char *module, const char *name, char **strings,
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

#endif

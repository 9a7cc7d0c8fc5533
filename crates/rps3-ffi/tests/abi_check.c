/* A C host of rps3.h, for python/tests/test_ffi.py: checks the ABI sizes,
 * then reads "model z alpha beta" lines from stdin and prints, per line, the
 * inverse kinematics, the forward kinematics of those lengths (cold, from
 * the home pose) and the Jacobian, %.17g. Lines "fk l1 l2 l3 gz ga gb"
 * print a forward solve from a given guess; "cycle" runs a short
 * controller sequence and prints its commands; "hold law kp ki kd cp ci kv
 * kvi c1 c2 c3 f1 f2 f3 n" (SI) runs a controller n periods of 1 ms on
 * fixed joint commands c and feedback f and prints its last commands. */
#include <stdio.h>
#include <string.h>
#include "rps3.h"

static int check_sizes(void) {
    rps3_abi_sizes_t s;
    if (rps3_abi_version() != RPS3_ABI_VERSION) {
        printf("abi-mismatch\n");
        return 1;
    }
    s = rps3_abi_sizes();
    if (s.drive != sizeof(rps3_drive) || s.geometry != sizeof(rps3_geometry) || s.forward != sizeof(rps3_forward_result) ||
        s.jacobian != sizeof(rps3_jacobian_result) ||
        s.controller_config != sizeof(rps3_controller_config) || s.cycle != sizeof(rps3_cycle) ||
        s.leg_state != sizeof(rps3_leg_state)) {
        printf("abi-mismatch\n");
        return 1;
    }
    printf("abi-ok\n");
    return 0;
}

int main(void) {
    char word[16];
    int handles[2];
    rps3_forward_options cold = {1e-14, 120, 0};
    if (check_sizes()) return 1;
    handles[0] = rps3_kinematics_open(rps3_thesis_geometry(), RPS3_MODEL_THESIS);
    handles[1] = rps3_kinematics_open(rps3_thesis_geometry(), RPS3_MODEL_EXACT);
    while (scanf("%15s", word) == 1) {
        if (strcmp(word, "pose") == 0) {
            int m;
            rps3_pose q;
            rps3_inverse_result ik;
            rps3_forward_result fk;
            rps3_jacobian_result j;
            if (scanf("%d %lf %lf %lf", &m, &q.z, &q.alpha, &q.beta) != 4) return 2;
            ik = rps3_inverse(handles[m], q);
            fk = rps3_forward(handles[m], ik.legs, rps3_kinematics_home(handles[m]), cold);
            j = rps3_jacobian(handles[m], q);
            printf("%d %.17g %.17g %.17g %d %u %.17g %.17g %.17g %d", ik.status, ik.legs.length[0],
                   ik.legs.length[1], ik.legs.length[2], fk.status, fk.iterations, fk.pose.z,
                   fk.pose.alpha, fk.pose.beta, j.status);
            for (int r = 0; r < 3; r++)
                for (int c = 0; c < 3; c++) printf(" %.17g", j.j[r][c]);
            printf("\n");
        } else if (strcmp(word, "hold") == 0) {
            rps3_controller_config c = {0, 1e-3, 1000.0, {{0}, {0}, {0}}};
            rps3_legs cmd, fb;
            rps3_cycle out = {0};
            int n, h;
            if (scanf("%d %lf %lf %lf %lf %lf %lf %lf", &c.law, &c.gains.position[0], &c.gains.position[1],
                      &c.gains.position[2], &c.gains.contour[0], &c.gains.contour[1],
                      &c.gains.precompensation[0], &c.gains.precompensation[1]) != 8 ||
                scanf("%lf %lf %lf %lf %lf %lf %d", &cmd.length[0], &cmd.length[1], &cmd.length[2],
                      &fb.length[0], &fb.length[1], &fb.length[2], &n) != 7)
                return 2;
            h = rps3_controller_open(handles[0], c);
            printf("%d", rps3_controller_reset(h, fb, cmd));
            for (int k = 0; k < n; k++) out = rps3_controller_cycle(h, cmd, fb);
            printf(" %d %.17g %.17g %.17g\n", out.status, out.command[0], out.command[1], out.command[2]);
            rps3_controller_close(h);
        } else if (strcmp(word, "fk") == 0) {
            rps3_legs l;
            rps3_pose g;
            rps3_forward_result fk;
            if (scanf("%lf %lf %lf %lf %lf %lf", &l.length[0], &l.length[1], &l.length[2], &g.z,
                      &g.alpha, &g.beta) != 6)
                return 2;
            fk = rps3_forward(handles[0], l, g, cold);
            printf("%d %s %.17g %.17g %.17g\n", fk.status, rps3_status_message(fk.status), fk.pose.z,
                   fk.pose.alpha, fk.pose.beta);
        } else if (strcmp(word, "cycle") == 0) {
            /* A CCPM controller on the leg model: a 1 mm z step, 3000 periods. */
            rps3_controller_config c = {RPS3_LAW_CCPM, 1e-3, 1000.0, rps3_thesis_gains(RPS3_LAW_CCPM)};
            rps3_pose home = rps3_kinematics_home(handles[0]);
            rps3_legs l0 = rps3_inverse(handles[0], home).legs, cmd;
            rps3_vector one = {{1.0, 1.0, 1.0}};
            int h = rps3_controller_open(handles[0], c);
            int legs = rps3_legs_open(1e-3, l0, one);
            rps3_leg_state s = rps3_legs_lengths(legs);
            rps3_pose target = home;
            target.z += 1e-3;
            cmd = rps3_inverse(handles[0], target).legs;
            printf("%d %d %d", h >= 0, legs >= 0, rps3_controller_reset(h, l0, l0));
            for (int k = 0; k < 3000; k++) {
                rps3_cycle out = rps3_controller_cycle(h, cmd, s.legs);
                rps3_vector u = {{out.command[0], out.command[1], out.command[2]}};
                if (out.status != RPS3_OK) { printf(" fault %d", out.fault); break; }
                s = rps3_legs_step(legs, u);
            }
            printf(" %.17g %.17g %.17g\n", s.legs.length[0], s.legs.length[1], s.legs.length[2]);
            rps3_controller_close(h);
            rps3_legs_close(legs);
        }
    }
    return 0;
}

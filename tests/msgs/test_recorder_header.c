/*
 * tests/msgs/test_recorder_header.c - recorder_header (msgs/host/recorder.h): the per-period CSV
 * header for n joints.
 *
 * The two-joint headers must come out unchanged: the expected lines are the headers of today's
 * files as the run folders hold them (ctl.csv of firmware/port/linux/ctl_files.c, plant.csv of
 * host_sim/log.c; docs/timing-format.md and the readers in tools/ depend on them), written
 * out here by hand, not produced by the code under test. Every check is exact.
 */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <string.h>
#include <cmocka.h>

#include "msgs/host/recorder.h"

static const char *const ctl_cols[] = {"t_s", "q_d%u_rad", "qm%u_rad", "qd%u_rad_s", "u%u",
                                       "mode%u", "fault", "cycle", "state_seq", "fresh", "missed",
                                       NULL};
static const char *const plant_cols[] = {
    "t_s", "q%u_rad", "dq%u_rad_s", "tau%u_nm", "u%u", "ia%u_a", "tip_x_m", "tip_y_m", "f_x_n",
    "f_y_n", "x_m", "y_m", "theta_rad", "enc%u_gray", "incr%u_counts", "wheel_l_counts",
    "wheel_r_counts", "force_x_raw", "force_y_raw", "clearance_m", NULL};

/* Two joints: the files' headers, byte for byte. */
static void test_two_joints_unchanged(void **state)
{
    char buf[1024];
    const char *ctl = "t_s,q_d1_rad,q_d2_rad,qm1_rad,qm2_rad,qd1_rad_s,qd2_rad_s,u1,u2,mode1,"
                      "mode2,fault,cycle,state_seq,fresh,missed\n";
    const char *plant = "t_s,q1_rad,q2_rad,dq1_rad_s,dq2_rad_s,tau1_nm,tau2_nm,u1,u2,ia1_a,ia2_a,"
                        "tip_x_m,tip_y_m,f_x_n,f_y_n,x_m,y_m,theta_rad,enc1_gray,enc2_gray,"
                        "incr1_counts,incr2_counts,wheel_l_counts,wheel_r_counts,force_x_raw,"
                        "force_y_raw,clearance_m\n";
    (void)state;
    assert_int_equal(recorder_header(buf, sizeof buf, ctl_cols, 2u), strlen(ctl));
    assert_string_equal(buf, ctl);
    assert_int_equal(recorder_header(buf, sizeof buf, plant_cols, 2u), strlen(plant));
    assert_string_equal(buf, plant);
}

/* n joints: every per-joint column n times, numbered 1..n, the others once. */
static void test_n_joints(void **state)
{
    static const char *const cols[] = {"t_s", "u%u", "enc%u_gray", "fault", NULL};
    char buf[256];
    (void)state;
    assert_true(recorder_header(buf, sizeof buf, cols, 1u) > 0u);
    assert_string_equal(buf, "t_s,u1,enc1_gray,fault\n");
    assert_true(recorder_header(buf, sizeof buf, cols, 3u) > 0u);
    assert_string_equal(buf, "t_s,u1,u2,u3,enc1_gray,enc2_gray,enc3_gray,fault\n");
    assert_true(recorder_header(buf, sizeof buf, cols, 4u) > 0u);
    assert_string_equal(buf, "t_s,u1,u2,u3,u4,enc1_gray,enc2_gray,enc3_gray,enc4_gray,fault\n");
}

/* Refused with 0 and "": a count outside 1..4, a name with another conversion, a buffer one byte
 * too short (the exact fit passes). */
static void test_refusals(void **state)
{
    static const char *const bad[] = {"t_s", "x%d", NULL};
    static const char *const two[] = {"u%u%u", NULL};
    static const char *const end[] = {"u%", NULL};
    static const char *const cols[] = {"t_s", "u%u", NULL};
    char buf[64];
    (void)state;
    assert_int_equal(recorder_header(buf, sizeof buf, cols, 0u), 0u);
    assert_string_equal(buf, "");
    assert_int_equal(recorder_header(buf, sizeof buf, cols, 5u), 0u);
    assert_int_equal(recorder_header(buf, sizeof buf, bad, 2u), 0u);
    assert_int_equal(recorder_header(buf, sizeof buf, two, 2u), 0u);
    assert_int_equal(recorder_header(buf, sizeof buf, end, 2u), 0u);
    assert_string_equal(buf, "");
    /* "t_s,u1,u2\n" is 10 characters: 11 bytes with the NUL fit, 10 do not */
    assert_int_equal(recorder_header(buf, 11u, cols, 2u), 10u);
    assert_int_equal(recorder_header(buf, 10u, cols, 2u), 0u);
    assert_string_equal(buf, "");
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_two_joints_unchanged),
        cmocka_unit_test(test_n_joints),
        cmocka_unit_test(test_refusals),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}

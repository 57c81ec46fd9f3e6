/* host_sim/camera.h: the eye-in-hand pinhole camera. References: the geometry of the manual's
 * Chapter 10 (docs/camera.md): the object's points P1 = 0 and P2 = [0.1 0 0] m seen from the
 * relative pose x_c,o = [-0.1 0.1 0.6 -pi/3] give the features the manual prints for 10.10 and
 * 10.11 (s_d = [-0.1250 0.0945 0.1667 -1.0472], the segment's midpoint, length and angle), and
 * by hand X1 = -0.1 / 0.6, Y1 = 0.1 / 0.6, X2 = (-0.1 + 0.1 cos(pi/3)) / 0.6, Y2 = (0.1 - 0.1
 * sin(pi/3)) / 0.6. The camera is placed at 10.8's start x_c(0) = [1 1 0.5 pi/4], the object
 * where that relative pose puts it. Bounds at each assertion. */
#include <math.h>
#include <setjmp.h>
#include <stdarg.h>
#include <stddef.h>
#include <string.h>

#include <cmocka.h>

#include "host_sim/camera.h"
#include "host_sim/plant.h"

#define PI 3.14159265358979323846

/* The object frame in the base frame for a camera at x_c and the object at rel in its frame. */
static void place_object(camera_params_t *p, const double x_c[4], const double rel[4])
{
    const double c = cos(x_c[3]), s = sin(x_c[3]);
    p->obj_pose[0] = x_c[0] + c * rel[0] - s * rel[1];
    p->obj_pose[1] = x_c[1] + s * rel[0] + c * rel[1];
    p->obj_pose[2] = x_c[2] + rel[2];
    p->obj_pose[3] = x_c[3] + rel[3];
}

static const double X_C0[4] = {1.0, 1.0, 0.5, PI / 4.0};      /* 10.8-10.11: x_c(0) */
static const double X_DO[4] = {-0.1, 0.1, 0.6, -PI / 3.0};    /* 10.4-10.11: x_d,o */

/* The defaults (P1, P2), enabled, the object at x_d,o from a camera at x_c(0); f_px pixels. */
static camera_params_t chapter10(double f_px)
{
    camera_params_t p;
    camera_params_default(&p);
    p.enabled = 1;
    place_object(&p, X_C0, X_DO);
    p.f_px = f_px;
    return p;
}

static void test_manual_features(void **state)
{
    (void)state;
    const camera_params_t p = chapter10(0.0);
    camera_t cam;
    camera_reset(&cam, &p);
    camera_image_t im;
    camera_sense(&cam, X_C0, NULL, &im);
    const double want[4] = {-0.1 / 0.6, 0.1 / 0.6, (-0.1 + 0.1 * cos(PI / 3.0)) / 0.6,
                            (0.1 - 0.1 * sin(PI / 3.0)) / 0.6};
    /* exact geometry on both sides: double rounding of a few rotations, 1e-15 relative; bound
     * 1e-12 */
    for (int i = 0; i < 2; ++i) {
        assert_int_equal(im.status[i], CAMERA_PT_OK);
        assert_true(fabs(im.s[i][0] - want[2 * i]) <= 1e-12);
        assert_true(fabs(im.s[i][1] - want[2 * i + 1]) <= 1e-12);
        assert_true(fabs(im.z_c_m[i] - 0.6) <= 1e-12);
    }
    /* the manual's printed segment features of that pose, to its 4 decimals (half a unit of the
     * last digit, 5e-5): midpoint, length, angle of P1 -> P2 */
    const double xm = 0.5 * (im.s[0][0] + im.s[1][0]), ym = 0.5 * (im.s[0][1] + im.s[1][1]);
    const double len = hypot(im.s[1][0] - im.s[0][0], im.s[1][1] - im.s[0][1]);
    const double ang = atan2(im.s[1][1] - im.s[0][1], im.s[1][0] - im.s[0][0]);
    print_message("camera: s_d = [%.4f %.4f %.4f %.4f] (manual [-0.1250 0.0945 0.1667 -1.0472])\n",
                  xm, ym, len, ang);
    assert_true(fabs(xm - -0.1250) <= 5e-5);
    assert_true(fabs(ym - 0.0945) <= 5e-5);
    assert_true(fabs(len - 0.1667) <= 5e-5);
    assert_true(fabs(ang - -1.0472) <= 5e-5);
}

static void test_pixels_quantize_and_status(void **state)
{
    (void)state;
    camera_params_t p = chapter10(800.0);
    p.u0_px = 320.0;
    p.v0_px = 240.0;
    p.width_px = 640;
    p.height_px = 480;
    p.quantize = 1;
    assert_int_equal(camera_params_check(&p), 0);
    camera_t cam;
    camera_reset(&cam, &p);
    camera_image_t im;
    camera_sense(&cam, X_C0, NULL, &im);
    /* whole pixels: X^ = (round(u0 + f X) - u0) / f, within half a pixel of X: 0.5 / f */
    const double x1 = -0.1 / 0.6;
    assert_true(fabs(im.s[0][0] - x1) <= 0.5 / p.f_px);
    assert_true(fabs(im.s[0][0] * p.f_px - floor(im.s[0][0] * p.f_px + 0.5)) <= 1e-9);
    /* outside: the camera moved 1 m aside sees the points beyond the image's 640 px */
    const double far[4] = {X_C0[0] + 1.0, X_C0[1], X_C0[2], X_C0[3]};
    camera_reset(&cam, &p);
    camera_sense(&cam, far, NULL, &im);
    assert_int_equal(im.status[0], CAMERA_PT_OUTSIDE);
    assert_true(fabs(im.s[0][0]) + fabs(im.s[0][1]) <= 0.0); /* a status, never a number */
    /* behind: the camera lowered below the object plane (z_c = 1.1 - 1.2 < 0) */
    const double low[4] = {X_C0[0], X_C0[1], 1.2, X_C0[3]};
    camera_reset(&cam, &p);
    camera_sense(&cam, low, NULL, &im);
    assert_int_equal(im.status[0], CAMERA_PT_BEHIND);
    assert_int_equal(im.status[1], CAMERA_PT_BEHIND);
}

static void test_frames_held_and_noise(void **state)
{
    (void)state;
    camera_params_t p = chapter10(800.0);
    p.noise_px = 0.5;
    p.frame_periods = 4; /* a frame every 4 ms, the laws' period */
    camera_t cam;
    camera_reset(&cam, &p);
    sensors_rng_t rng, rng2;
    sensors_rng_seed(&rng, 7u);
    sensors_rng_seed(&rng2, 7u);
    camera_image_t im[8];
    double x[4] = {X_C0[0], X_C0[1], X_C0[2], X_C0[3]};
    for (int k = 0; k < 8; ++k) {
        x[0] = X_C0[0] + 0.001 * k; /* the camera moves: only a new frame shows it */
        camera_sense(&cam, x, &rng, &im[k]);
    }
    /* frames 0 and 1 at periods 0 and 4; held (the same bytes) in between */
    assert_int_equal(im[0].frame, 0);
    assert_int_equal(im[3].frame, 0);
    assert_int_equal(im[4].frame, 1);
    assert_memory_equal(&im[1], &im[0], sizeof im[0]);
    assert_memory_equal(&im[7], &im[4], sizeof im[0]);
    /* noise drawn only for the new frames: 2 frames x 2 points x 2 axes = 8 draws, so the
     * generator is where 8 draws put a copy of it */
    for (int d = 0; d < 8; ++d) {
        (void)sensors_rng_gauss(&rng2);
    }
    assert_true(sensors_rng_u64(&rng) == sensors_rng_u64(&rng2));
    /* and the noise is there: within 6 sigma (3 px / f) of the exact feature, not equal to it */
    const double x1 = (-0.1) / 0.6;
    assert_true(fabs(im[0].s[0][0] - x1) <= 3.0 / p.f_px);
    assert_true(fabs(im[0].s[0][0] - x1) > 0.0);
}

static void test_bad_params(void **state)
{
    (void)state;
    camera_params_t p;
    camera_params_default(&p);
    assert_int_equal(camera_params_check(&p), 0);
    camera_params_t b = p;
    b.n_points = 0;
    assert_int_equal(camera_params_check(&b), -1);
    b = p;
    b.n_points = CAMERA_MAX_POINTS + 1;
    assert_int_equal(camera_params_check(&b), -1);
    b = p;
    b.frame_periods = 0;
    assert_int_equal(camera_params_check(&b), -1);
    b = p;
    b.z_min_m = 0.0;
    assert_int_equal(camera_params_check(&b), -1);
    b = p;
    b.obj_pose[2] = NAN;
    assert_int_equal(camera_params_check(&b), -1);
    b = p;
    b.f_px = -1.0;
    assert_int_equal(camera_params_check(&b), -1);
}

/* In the plant: only the SCARA kinds carry a camera; plant_sense reports the image of the
 * plant's true pose, equal to the camera's own projection of that pose (the same code path:
 * equality is the bound), and counts frames per plant_sense. */
static void test_in_the_plant(void **state)
{
    (void)state;
    plant_config_t c;
    plant_config_default(&c);
    c.camera = chapter10(0.0);
    c.kind = plant_kind_arm2;
    assert_int_equal(plant_config_check(&c), -1);
    c.kind = plant_kind_scara_kin;
    c.q0_rad[0] = 0.7953988301841436;
    c.q0_rad[1] = -1.5907976603682872;
    assert_int_equal(plant_config_check(&c), 0);
    static plant_t p;
    assert_int_equal(plant_init(&p, &c), 0);
    plant_sensors_t sens;
    plant_sense(&p, &sens);
    assert_int_equal(sens.camera_points, 2);
    const double x_ee[4] = {sens.truth.tip_m[0], sens.truth.tip_m[1], sens.truth.tip_z_m,
                            sens.truth.tip_phi_rad};
    camera_t cam;
    camera_reset(&cam, &c.camera);
    camera_image_t im;
    camera_sense(&cam, x_ee, NULL, &im);
    assert_memory_equal(&im, &sens.camera, sizeof im);
    plant_sense(&p, &sens);
    assert_int_equal(sens.camera.frame, 1); /* frame_periods 1: one per plant_sense */
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_manual_features),
        cmocka_unit_test(test_pixels_quantize_and_status),
        cmocka_unit_test(test_frames_held_and_noise),
        cmocka_unit_test(test_bad_params),
        cmocka_unit_test(test_in_the_plant),
    };
    return cmocka_run_group_tests(tests, NULL, NULL);
}

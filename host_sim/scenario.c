/* scenario.c - see scenario.h. A table maps (section, key) to a field of scenario_t with its
 * type and range, so the documentation (docs/scenario-format.md) and the parser list the same
 * keys. The line level (reader, syntax check, first error, escaping) is msgs/host/scenario_file.h,
 * shared with the controller's parser. */
#include "host_sim/scenario.h"

#include <errno.h>
#include <ini.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "msgs/host/scenario_file.h"

typedef enum { t_double, t_int, t_u64, t_kind, t_drive, t_motor_drive, t_mode, t_bool } ftype_t;

typedef struct {
    const char *section;
    const char *key;
    ftype_t type;
    size_t offset;
    double lo, hi;  /* closed range for t_double / t_int */
    int lo_open;    /* 1: lo excluded */
} field_t;

#define F(sec, key, type, member, lo, hi, open) {sec, key, type, offsetof(scenario_t, member), lo, hi, open}
#define BIG 1e12
static const field_t fields[] = {
    F("plant", "kind", t_kind, plant.kind, 0, 0, 0),
    F("plant", "drive", t_drive, plant.arm_drive, 0, 0, 0),
    F("plant", "plane", t_bool, plant.plane_enabled, 0, 0, 0),
    F("plant", "cmd_limit", t_double, plant.cmd_limit, 0, BIG, 1),
    F("drive", "supply_v", t_double, plant.rating.supply_v, 0, BIG, 1),
    F("drive", "current_limit_a", t_double, plant.rating.current_limit_a, 0, BIG, 1),
    F("drive", "slew_v_per_s", t_double, plant.rating.slew_v_per_s, 0, BIG, 1),
    F("drive", "torque_limit_nm", t_double, plant.rating.torque_limit_nm, 0, BIG, 1),
    F("sim", "period_s", t_double, plant.period_s, 0, 1, 1),
    F("sim", "substeps", t_int, plant.substeps, 1, PLANT_MAX_SUBSTEPS, 0),
    F("sim", "duration_s", t_double, duration_s, 0, 1e7, 0),
    F("sim", "seed", t_u64, plant.seed, 0, 0, 0),
    F("initial", "q1_rad", t_double, plant.q0_rad[0], -BIG, BIG, 0),
    F("initial", "q2_rad", t_double, plant.q0_rad[1], -BIG, BIG, 0),
    F("initial", "dq1_rad_s", t_double, plant.dq0_rad_s[0], -BIG, BIG, 0),
    F("initial", "dq2_rad_s", t_double, plant.dq0_rad_s[1], -BIG, BIG, 0),
    F("initial", "q3_rad", t_double, plant.q0_rad[2], -BIG, BIG, 0),
    F("initial", "q4_rad", t_double, plant.q0_rad[3], -BIG, BIG, 0),
    F("initial", "dq3_rad_s", t_double, plant.dq0_rad_s[2], -BIG, BIG, 0),
    F("initial", "dq4_rad_s", t_double, plant.dq0_rad_s[3], -BIG, BIG, 0),
    F("initial", "x_m", t_double, plant.pose0[0], -BIG, BIG, 0),
    F("initial", "y_m", t_double, plant.pose0[1], -BIG, BIG, 0),
    F("initial", "theta_rad", t_double, plant.pose0[2], -BIG, BIG, 0),
    F("input", "mode1", t_mode, input.act[0].mode, 0, 0, 0),
    F("input", "value1", t_double, input.act[0].value, -BIG, BIG, 0),
    F("input", "mode2", t_mode, input.act[1].mode, 0, 0, 0),
    F("input", "value2", t_double, input.act[1].value, -BIG, BIG, 0),
    F("input", "mode3", t_mode, input.act[2].mode, 0, 0, 0),
    F("input", "value3", t_double, input.act[2].value, -BIG, BIG, 0),
    F("input", "mode4", t_mode, input.act[3].mode, 0, 0, 0),
    F("input", "value4", t_double, input.act[3].value, -BIG, BIG, 0),
    F("arm2", "a1_m", t_double, plant.arm.a1_m, 0, BIG, 1),
    F("arm2", "a2_m", t_double, plant.arm.a2_m, 0, BIG, 1),
    F("arm2", "l1_m", t_double, plant.arm.l1_m, 0, BIG, 0),
    F("arm2", "l2_m", t_double, plant.arm.l2_m, 0, BIG, 0),
    F("arm2", "m_l1_kg", t_double, plant.arm.m_l1_kg, 0, BIG, 1),
    F("arm2", "m_l2_kg", t_double, plant.arm.m_l2_kg, 0, BIG, 1),
    F("arm2", "i_l1_kgm2", t_double, plant.arm.i_l1_kgm2, 0, BIG, 0),
    F("arm2", "i_l2_kgm2", t_double, plant.arm.i_l2_kgm2, 0, BIG, 0),
    F("arm2", "k_r1", t_double, plant.arm.k_r1, 0, BIG, 1),
    F("arm2", "k_r2", t_double, plant.arm.k_r2, 0, BIG, 1),
    F("arm2", "m_m1_kg", t_double, plant.arm.m_m1_kg, 0, BIG, 0),
    F("arm2", "m_m2_kg", t_double, plant.arm.m_m2_kg, 0, BIG, 0),
    F("arm2", "i_m1_kgm2", t_double, plant.arm.i_m1_kgm2, 0, BIG, 0),
    F("arm2", "i_m2_kgm2", t_double, plant.arm.i_m2_kgm2, 0, BIG, 0),
    F("arm2", "m_load_kg", t_double, plant.arm.m_load_kg, 0, BIG, 0),
    F("arm2", "g_m_s2", t_double, plant.arm.g_m_s2, 0, BIG, 0),
    F("arm2", "f_v1_nm_s_rad", t_double, plant.arm.f_v_nm_s_rad[0], 0, BIG, 0),
    F("arm2", "f_v2_nm_s_rad", t_double, plant.arm.f_v_nm_s_rad[1], 0, BIG, 0),
    F("motor", "r_a_ohm", t_double, plant.motor.r_a_ohm, 0, BIG, 1),
    F("motor", "l_a_h", t_double, plant.motor.l_a_h, 0, BIG, 0),
    F("motor", "k_v_v_s_rad", t_double, plant.motor.k_v_v_s_rad, 0, BIG, 0),
    F("motor", "k_t_nm_a", t_double, plant.motor.k_t_nm_a, 0, BIG, 0),
    F("motor", "i_m_kg_m2", t_double, plant.motor.i_m_kg_m2, 0, BIG, 1),
    F("motor", "f_m_nm_s_rad", t_double, plant.motor.f_m_nm_s_rad, 0, BIG, 0),
    F("motor", "g_v", t_double, plant.motor.g_v, 0, BIG, 1),
    F("motor", "t_v_s", t_double, plant.motor.t_v_s, 0, BIG, 0),
    F("motor", "drive", t_motor_drive, plant.motor.drive, 0, 0, 0),
    F("motor", "k_i_v_a", t_double, plant.motor.k_i_v_a, 0, BIG, 0),
    F("motor", "k_ci_1_s", t_double, plant.motor.k_ci_1_s, 0, BIG, 0),
    F("motor", "t_ci_s", t_double, plant.motor.t_ci_s, 0, BIG, 0),
    F("motor", "v_max_v", t_double, plant.motor.v_max_v, 0, BIG, 1),
    F("motor", "i_max_a", t_double, plant.motor.i_max_a, 0, BIG, 1),
    F("motor", "k_r", t_double, plant.motor.k_r, 0, BIG, 1),
    F("joint", "k_m_rad_v_s", t_double, plant.joint.k_m_rad_v_s, 0, BIG, 1),
    F("joint", "t_m_s", t_double, plant.joint.t_m_s, 0, BIG, 1),
    F("joint", "k_tp_v_rad", t_double, plant.joint.k_tp_v_rad, 0, BIG, 1),
    F("joint", "k_tv_v_s_rad", t_double, plant.joint.k_tv_v_s_rad, 0, BIG, 1),
    F("planar3", "a1_m", t_double, plant.planar_a_m[0], 0, BIG, 1),
    F("planar3", "a2_m", t_double, plant.planar_a_m[1], 0, BIG, 1),
    F("planar3", "a3_m", t_double, plant.planar_a_m[2], 0, BIG, 1),
    F("scara", "a1_m", t_double, plant.scara_a_m[0], 0, BIG, 1),
    F("scara", "a2_m", t_double, plant.scara_a_m[1], 0, BIG, 1),
    F("scara", "m_l3_kg", t_double, plant.scara_last.m_l3_kg, 0, BIG, 1),
    F("scara", "i_l4_kgm2", t_double, plant.scara_last.i_l4_kgm2, 0, BIG, 1),
    F("scara", "f_v3_n_s_m", t_double, plant.scara_last.f_v3_n_s_m, 0, BIG, 0),
    F("scara", "f_v4_nm_s_rad", t_double, plant.scara_last.f_v4_nm_s_rad, 0, BIG, 0),
    F("base", "r_m", t_double, plant.base.r_m, 0, BIG, 1),
    F("base", "d_m", t_double, plant.base.d_m, 0, BIG, 1),
    F("base", "tau_s", t_double, plant.base.tau_s, 0, BIG, 1),
    F("base", "w_max_rad_s", t_double, plant.base.w_max_rad_s, 0, BIG, 1),
    F("base", "slip_l", t_double, plant.base.slip_l, 0, 0.999999, 0),
    F("base", "slip_r", t_double, plant.base.slip_r, 0, 0.999999, 0),
    F("camera", "enabled", t_bool, plant.camera.enabled, 0, 0, 0),
    F("camera", "points", t_int, plant.camera.n_points, 1, CAMERA_MAX_POINTS, 0),
    F("camera", "p1_x_m", t_double, plant.camera.p_obj_m[0][0], -BIG, BIG, 0),
    F("camera", "p1_y_m", t_double, plant.camera.p_obj_m[0][1], -BIG, BIG, 0),
    F("camera", "p1_z_m", t_double, plant.camera.p_obj_m[0][2], -BIG, BIG, 0),
    F("camera", "p2_x_m", t_double, plant.camera.p_obj_m[1][0], -BIG, BIG, 0),
    F("camera", "p2_y_m", t_double, plant.camera.p_obj_m[1][1], -BIG, BIG, 0),
    F("camera", "p2_z_m", t_double, plant.camera.p_obj_m[1][2], -BIG, BIG, 0),
    F("camera", "p3_x_m", t_double, plant.camera.p_obj_m[2][0], -BIG, BIG, 0),
    F("camera", "p3_y_m", t_double, plant.camera.p_obj_m[2][1], -BIG, BIG, 0),
    F("camera", "p3_z_m", t_double, plant.camera.p_obj_m[2][2], -BIG, BIG, 0),
    F("camera", "p4_x_m", t_double, plant.camera.p_obj_m[3][0], -BIG, BIG, 0),
    F("camera", "p4_y_m", t_double, plant.camera.p_obj_m[3][1], -BIG, BIG, 0),
    F("camera", "p4_z_m", t_double, plant.camera.p_obj_m[3][2], -BIG, BIG, 0),
    F("camera", "obj_x_m", t_double, plant.camera.obj_pose[0], -BIG, BIG, 0),
    F("camera", "obj_y_m", t_double, plant.camera.obj_pose[1], -BIG, BIG, 0),
    F("camera", "obj_z_m", t_double, plant.camera.obj_pose[2], -BIG, BIG, 0),
    F("camera", "obj_phi_rad", t_double, plant.camera.obj_pose[3], -BIG, BIG, 0),
    F("camera", "mount_x_m", t_double, plant.camera.mount[0], -BIG, BIG, 0),
    F("camera", "mount_y_m", t_double, plant.camera.mount[1], -BIG, BIG, 0),
    F("camera", "mount_z_m", t_double, plant.camera.mount[2], -BIG, BIG, 0),
    F("camera", "mount_phi_rad", t_double, plant.camera.mount[3], -BIG, BIG, 0),
    F("camera", "f_px", t_double, plant.camera.f_px, 0, BIG, 0),
    F("camera", "u0_px", t_double, plant.camera.u0_px, -BIG, BIG, 0),
    F("camera", "v0_px", t_double, plant.camera.v0_px, -BIG, BIG, 0),
    F("camera", "width_px", t_int, plant.camera.width_px, 0, 100000, 0),
    F("camera", "height_px", t_int, plant.camera.height_px, 0, 100000, 0),
    F("camera", "quantize", t_bool, plant.camera.quantize, 0, 0, 0),
    F("camera", "noise_px", t_double, plant.camera.noise_px, 0, BIG, 0),
    F("camera", "frame_periods", t_int, plant.camera.frame_periods, 1, 100000, 0),
    F("camera", "z_min_m", t_double, plant.camera.z_min_m, 0, BIG, 1),
    F("plane", "o_r_x_m", t_double, plant.plane.o_r_m[0], -BIG, BIG, 0),
    F("plane", "o_r_y_m", t_double, plant.plane.o_r_m[1], -BIG, BIG, 0),
    F("plane", "angle_rad", t_double, plant.plane.angle_rad, -BIG, BIG, 0),
    F("plane", "k_n_m", t_double, plant.plane.k_n_m, 0, BIG, 0),
    F("plane", "c_n_s_m", t_double, plant.plane.c_n_s_m, 0, BIG, 0),
    F("plane", "mu", t_double, plant.plane.mu, 0, BIG, 0),
    F("plane", "b_t_n_s_m", t_double, plant.plane.b_t_n_s_m, 0, BIG, 0),
    F("plane", "v_eps_m_s", t_double, plant.plane.v_eps_m_s, 0, BIG, 1),
    F("sensors", "enc_bits", t_int, plant.enc[0].bits, 1, 32, 0),
    F("sensors", "enc1_gear", t_double, plant.enc[0].gear, 0, BIG, 1),
    F("sensors", "enc2_gear", t_double, plant.enc[1].gear, 0, BIG, 1),
    F("sensors", "enc3_gear", t_double, plant.enc[2].gear, 0, BIG, 1),
    F("sensors", "enc4_gear", t_double, plant.enc[3].gear, 0, BIG, 1),
    F("sensors", "enc1_offset_rad", t_double, plant.enc[0].offset_rad, -BIG, BIG, 0),
    F("sensors", "enc2_offset_rad", t_double, plant.enc[1].offset_rad, -BIG, BIG, 0),
    F("sensors", "enc3_offset_rad", t_double, plant.enc[2].offset_rad, -BIG, BIG, 0),
    F("sensors", "enc4_offset_rad", t_double, plant.enc[3].offset_rad, -BIG, BIG, 0),
    F("sensors", "enc_noise_counts", t_double, plant.enc[0].noise_counts, 0, BIG, 0),
    F("sensors", "incr_cpr", t_double, plant.incr[0].cpr, 0, BIG, 1),
    F("sensors", "incr1_gear", t_double, plant.incr[0].gear, 0, BIG, 1),
    F("sensors", "incr2_gear", t_double, plant.incr[1].gear, 0, BIG, 1),
    F("sensors", "incr3_gear", t_double, plant.incr[2].gear, 0, BIG, 1),
    F("sensors", "incr4_gear", t_double, plant.incr[3].gear, 0, BIG, 1),
    F("sensors", "wheel_cpr", t_double, plant.wheel[0].cpr, 0, BIG, 1),
    F("sensors", "force_bias_n", t_double, plant.force.bias_n, -BIG, BIG, 0),
    F("sensors", "force_noise_n", t_double, plant.force.noise_std_n, 0, BIG, 0),
    F("sensors", "force_lsb_n", t_double, plant.force.lsb_n, 0, BIG, 1),
    F("sensors", "force_range_n", t_double, plant.force.range_n, 0, BIG, 1),
};
#define N_FIELDS (sizeof(fields) / sizeof(fields[0]))
static const char *const sections = "[plant] [sim] [initial] [input] [arm2] [motor] [joint] "
                                    "[base] [plane] [sensors] [drive] [faults] [plan]";

typedef struct {
    scenario_file_t file; /* the input, line syntax and first error (msgs/host/scenario_file.h) */
    scenario_t *s;
    const char *path;     /* the scenario's: [plan] workspace is relative to its directory */
} ctx_t;

static int is_controller_section(const char *sec)
{
    return strcmp(sec, "controller") == 0 || strncmp(sec, "controller.", 11) == 0 ||
           strcmp(sec, "trajectory") == 0 || strncmp(sec, "trajectory.", 11) == 0;
}

static int fail(ctx_t *c, const char *sec, const char *key, const char *expected,
                const char *got)
{
    scenario_file_fail(&c->file, sec, key, expected, got);
    return 0;
}

/* "one of arm2, joint, motor, base": the kind table's names, in plant_kind_t order. */
static void kind_names(char *buf, size_t len)
{
    int i;
    snprintf(buf, len, "one of ");
    for (i = 0; i < (int)plant_kind_count; ++i) {
        if (i > 0) {
            strncat(buf, ", ", len - strlen(buf) - 1u);
        }
        strncat(buf, plant_kind_name((plant_kind_t)i), len - strlen(buf) - 1u);
    }
}

static int enum_index(const char *v, const char *const *names, int n)
{
    int i;
    for (i = 0; i < n; ++i) {
        if (strcmp(v, names[i]) == 0) {
            return i;
        }
    }
    return -1;
}

static int set_field(ctx_t *c, const field_t *f, const char *sec, const char *key, const char *v)
{
    char *base = (char *)c->s + f->offset;
    char *end = NULL;
    char expected[128];
    switch (f->type) {
    case t_double: {
        double d = 0.0;
        const scenario_number_status_t st = scenario_number_parse(v, &d);
        if (st != scenario_number_ok || (f->lo_open ? !(d > f->lo) : !(d >= f->lo)) ||
            !(d <= f->hi)) {
            if (f->hi >= BIG && f->lo <= -BIG) {
                snprintf(expected, sizeof(expected), "a finite number");
            } else if (f->hi >= BIG) {
                snprintf(expected, sizeof(expected), "a number %s %g", f->lo_open ? ">" : ">=",
                         f->lo);
            } else {
                snprintf(expected, sizeof(expected), "a number in %s%g, %g]",
                         f->lo_open ? "(" : "[", f->lo, f->hi);
            }
            scenario_file_fail_why(&c->file, sec, key, expected, v,
                                   st != scenario_number_ok ? scenario_number_why(st) : NULL);
            return 0;
        }
        memcpy(base, &d, sizeof(d));
        return 1;
    }
    case t_int: {
        long l;
        errno = 0;
        l = strtol(v, &end, 10);
        if (*v == '\0' || *end != '\0' || errno == ERANGE || (double)l < f->lo ||
            (double)l > f->hi) {
            snprintf(expected, sizeof(expected), "an integer in [%g, %g]", f->lo, f->hi);
            return fail(c, sec, key, expected, v);
        }
        if (f->offset == offsetof(scenario_t, plant.enc[0].bits)) {
            const unsigned u = (unsigned)l;
            for (int j = 0; j < PLANT_MAX_ACT; ++j) {
                c->s->plant.enc[j].bits = u;
            }
        } else {
            const int i = (int)l;
            memcpy(base, &i, sizeof(i));
        }
        return 1;
    }
    case t_u64: {
        unsigned long long u;
        errno = 0;
        u = strtoull(v, &end, 0);
        if (*v == '\0' || *v == '-' || *end != '\0' || errno == ERANGE) {
            return fail(c, sec, key, "an unsigned 64-bit integer", v);
        }
        c->s->plant.seed = (uint64_t)u;
        return 1;
    }
    case t_kind: {
        const int k = plant_kind_from_name(v);
        if (k < 0) {
            char want[128];
            kind_names(want, sizeof want);
            return fail(c, sec, key, want, v);
        }
        c->s->plant.kind = (plant_kind_t)k;
        return 1;
    }
    case t_drive: {
        static const char *const n[2] = {"torque", "voltage"};
        const int k = enum_index(v, n, 2);
        if (k < 0) {
            return fail(c, sec, key, "one of torque, voltage", v);
        }
        c->s->plant.arm_drive = (arm2_plant_drive_t)k;
        return 1;
    }
    case t_motor_drive: {
        static const char *const n[2] = {"voltage", "current_pi"};
        const int k = enum_index(v, n, 2);
        if (k < 0) {
            return fail(c, sec, key, "one of voltage, current_pi", v);
        }
        c->s->plant.motor.drive = (motor_drive_t)k;
        return 1;
    }
    case t_mode: {
        const int k = plant_in_mode_from_name(v);
        plant_in_mode_t m;
        if (k < 0) {
            return fail(c, sec, key, "one of off, voltage, torque, velocity", v);
        }
        m = (plant_in_mode_t)k;
        memcpy(base, &m, sizeof(m));
        return 1;
    }
    case t_bool:
    default: {
        static const char *const n[4] = {"false", "true", "0", "1"};
        const int k = enum_index(v, n, 4);
        int b;
        if (k < 0) {
            return fail(c, sec, key, "one of true, false, 1, 0", v);
        }
        b = k & 1;
        memcpy(base, &b, sizeof(b));
        return 1;
    }
    }
}

/* [plan] workspace: the planning workspace's obstacles as plant truth (host_sim/obstacles.h). */
static int plan_key(ctx_t *c, const char *sec, const char *key, const char *value)
{
    char path[1024], why[SCENARIO_FILE_MSG_LEN];
    if (strcmp(key, "file") == 0) {
        return 1;
    }
    if (strcmp(key, "workspace") != 0) {
        return fail(c, sec, key, "file or workspace", key);
    }
    if (value[0] == '\0' || scenario_file_path(c->path, value, path, sizeof path) != 0) {
        return fail(c, sec, key, "a workspace file's path (relative to the scenario's directory)",
                    value);
    }
    if (obst_load(path, &c->s->plant.obst, why, sizeof why) != 0) {
        return fail(c, sec, key, why, value);
    }
    return 1;
}

static int handler(void *user, const char *sec, const char *key, const char *value)
{
    ctx_t *c = (ctx_t *)user;
    size_t i;
    int known_section = 0;
    char got[160];
    if (is_controller_section(sec)) {
        return 1;
    }
    if (strcmp(sec, "plan") == 0) { /* file: the controller's; workspace: the obstacles */
        return plan_key(c, sec, key, value);
    }
    if (strcmp(sec, LINK_FAULTS_SECTION) == 0) { /* both processes' section: link_faults.h */
        char fexp[300];
        const int fr = link_faults_key(&c->s->faults, key, value, fexp, sizeof fexp);
        return fr == LINK_FAULTS_OK ? 1 : fail(c, sec, key, fexp, fr == LINK_FAULTS_UNKNOWN_KEY ? key : value);
    }
    for (i = 0; i < N_FIELDS; ++i) {
        if (strcmp(fields[i].section, sec) == 0) {
            known_section = 1;
            if (strcmp(fields[i].key, key) == 0) {
                return set_field(c, &fields[i], sec, key, value);
            }
        }
    }
    if (!known_section) {
        char expected[200];
        snprintf(expected, sizeof(expected), "a section of %s or [controller*]/[trajectory*]",
                 sections);
        snprintf(got, sizeof(got), "[%s]", sec);
        return fail(c, sec, key, expected, got);
    }
    snprintf(got, sizeof(got), "%s", key);
    return fail(c, sec, key, "a key of this section (docs/scenario-format.md)", got);
}

void scenario_default(scenario_t *s)
{
    memset(s, 0, sizeof(*s));
    plant_config_default(&s->plant);
    s->input.act[0].mode = plant_in_off;
    s->input.act[1].mode = plant_in_off;
    s->duration_s = 1.0;
    link_faults_init(&s->faults);
}

/* Reads path through the shared reader into file (inside user, the handler's context), then
 * hands the overrides of sets (NULL: none) to the same handler: 0, or -1 with the one-line
 * message in err. */
static int read_file(const char *path, const scenario_sets_t *sets, scenario_file_t *file,
                     ini_handler h, void *user, char *err, size_t err_len)
{
    FILE *f = fopen(path, "r");
    int rc;
    if (f == NULL) {
        snprintf(err, err_len, "%s: cannot read the scenario file: %s", path, strerror(errno));
        return -1;
    }
    scenario_file_init_file(file, f);
    rc = ini_parse_stream(scenario_file_reader, file, h, user);
    const int read_errno = ferror(f) ? errno : 0;
    fclose(f);
    if (read_errno != 0 && !file->failed) { /* e.g. a directory: fopen succeeds, reading fails */
        snprintf(err, err_len, "%s: cannot read the scenario file: %s", path, strerror(read_errno));
        return -1;
    }
    if (!file->failed && rc == 0) {
        (void)scenario_file_apply_sets(file, sets, h, user);
    }
    if (file->failed) {
        scenario_file_error(file, path, err, err_len);
        return -1;
    }
    if (rc != 0) { /* a line scenario_file_reader accepted but inih did not (not expected) */
        snprintf(err, err_len, "%s:%d: expected '[section]', 'key = value' or a comment, got a "
                 "line inih cannot parse", path, rc);
        return -1;
    }
    return 0;
}

int scenario_load(const char *path, scenario_t *s, char *err, size_t err_len)
{
    return scenario_load_sets(path, NULL, s, err, err_len);
}

int scenario_load_sets(const char *path, const scenario_sets_t *sets, scenario_t *s, char *err,
                       size_t err_len)
{
    ctx_t c;
    scenario_default(s);
    c.s = s;
    c.path = path;
    if (read_file(path, sets, &c.file, handler, &c, err, err_len) != 0) {
        return -1;
    }
    if (s->plant.obst.robot != obst_robot_none &&
        (s->plant.obst.robot == obst_robot_arm) !=
            (s->plant.kind == plant_kind_arm2 || s->plant.kind == plant_kind_planar3_kin)) {
        snprintf(err, err_len, "%s:0: [plan] workspace: expected the workspace of this plant's "
                 "robot (arm2, planar3_kin: planar_arm; base: unicycle), got a %s", path,
                 s->plant.obst.robot == obst_robot_arm ? "planar_arm" : "unicycle");
        return -1;
    }
    /* keys that set one value for both encoders / per-axis settings */
    for (int j = 1; j < PLANT_MAX_ACT; ++j) {
        s->plant.enc[j].noise_counts = s->plant.enc[0].noise_counts;
        s->plant.incr[j].cpr = s->plant.incr[0].cpr;
    }
    s->plant.wheel[1].cpr = s->plant.wheel[0].cpr;
    plane_params_set_angle(&s->plant.plane, s->plant.plane.angle_rad);
    if (plant_config_check(&s->plant) != 0) {
        snprintf(err, err_len,
                 "%s:0: [plant] kind: expected parameters that pass the %s model's checks "
                 "(see docs/scenario-format.md), got '%s'",
                 path, plant_kind_name(s->plant.kind), plant_kind_name(s->plant.kind));
        return -1;
    }
    return 0;
}

typedef struct {
    scenario_file_t file;
    const char *const *keys;
    size_t n;
    double *values;
    int *found;
} numbers_ctx_t;

/* 1 if "SECTION.KEY" names section sec, key key. */
static int key_matches(const char *want, const char *sec, const char *key)
{
    const char *dot = strrchr(want, '.');
    const size_t sec_len = (size_t)(dot - want);
    return dot != NULL && strlen(sec) == sec_len && strncmp(want, sec, sec_len) == 0 &&
           strcmp(dot + 1, key) == 0;
}

static int numbers_handler(void *user, const char *sec, const char *key, const char *value)
{
    numbers_ctx_t *c = (numbers_ctx_t *)user;
    for (size_t i = 0; i < c->n; ++i) {
        if (key_matches(c->keys[i], sec, key)) {
            double d = 0.0;
            const scenario_number_status_t st = scenario_number_parse(value, &d);
            if (st != scenario_number_ok) {
                scenario_file_fail_why(&c->file, sec, key, "a number", value,
                                       scenario_number_why(st));
                return 0;
            }
            c->values[i] = d;
            c->found[i] = 1;
        }
    }
    return 1;
}

int scenario_numbers(const char *path, const scenario_sets_t *sets, const char *const *keys,
                     size_t n, double *values, int *found, char *err, size_t err_len)
{
    numbers_ctx_t c;
    for (size_t i = 0; i < n; ++i) {
        found[i] = 0;
        if (strchr(keys[i], '.') == NULL) {
            char ekey[128];
            scenario_file_escape(ekey, sizeof ekey, keys[i], strlen(keys[i]));
            snprintf(err, err_len, "%s:0: [] %s: expected SECTION.KEY, got '%s'", path, ekey,
                     ekey);
            return -1;
        }
    }
    c.keys = keys;
    c.n = n;
    c.values = values;
    c.found = found;
    return read_file(path, sets, &c.file, numbers_handler, &c, err, err_len);
}

/* In-process closed loop plant + app (harness.h). */
#include "tools/harness/harness.h"

#include <math.h>
#include <string.h>

#include "firmware/port/host/ctl_scenario.h"
#include "host_sim/plant_wire.h"
#include "host_sim/scenario.h"

int harness_init(harness_t *h, const plant_config_t *pc, const app_config_t *ac)
{
    memset(h, 0, sizeof *h);
    if (plant_init(&h->plant, pc) != 0 || plant_kind_joints(pc->kind) != (int)ac->n_joints) {
        return -1; /* or the plant's joints are not the controller's */
    }
    const app_status_t st = app_init(&h->app, ac);
    if (st != app_ok) {
        return -2 - (int)st;
    }
    const cycle_cfg_t cc = {CYCLE_WATCHDOG_DEFAULT, 1u}; /* seq from the sender, as over LCM */
    cycle_init(&h->cyc, &cc);
    return 0;
}

int harness_load(harness_t *h, const char *path, char *err, size_t err_len)
{
    return harness_load_sets(h, path, NULL, err, err_len);
}

int harness_load_sets(harness_t *h, const char *path, const scenario_sets_t *sets, char *err,
                      size_t err_len)
{
    scenario_t sc;
    app_config_t ac;
    if (scenario_load_sets(path, sets, &sc, err, err_len) != 0) {
        return -1;
    }
    if (ctl_scenario_load_sets(path, sets, &ac, NULL, err, err_len) != ctl_scenario_ok) {
        return -1;
    }
    const int rc = harness_init(h, &sc.plant, &ac);
    if (rc != 0) {
        snprintf(err, err_len, "%s: plant or controller init failed (%d)", path, rc);
        return -2;
    }
    h->duration_s = sc.duration_s;
    return 0;
}

void harness_log_header(harness_t *h)
{
    if (h->log != NULL) {
        fprintf(h->log, "t_s,q_d1_rad,q_d2_rad,q1_rad,q2_rad,e1_rad,e2_rad,qm1_rad,qm2_rad,"
                        "qd1_rad_s,qd2_rad_s,u1,u2,mode1,mode2,tau1_nm,tau2_nm,fault,"
                        "tip_x_m,tip_y_m,f_x_n,f_y_n,e_xc_m,e_yc_m,e_nu_ctl_m_s,lambda_n,"
                        "pose_x_m,pose_y_m,pose_th_rad,odo_x_m,odo_y_m,odo_th_rad,v_m_s,w_rad_s,"
                        "i_a_a,v_ref_v,m_load_hat_kg,dq1_rad_s,dq2_rad_s,e_nu_true_m_s,tip_d_x_m,tip_d_y_m,"
                        "qd_d1_rad_s,qd_d2_rad_s,qdd_d1_rad_s2,qdd_d2_rad_s2,clearance_m");
        for (unsigned j = 3u; j <= h->app.cfg.n_joints; ++j) {
            fprintf(h->log, ",q_d%u_rad,q%u_rad,e%u_rad,qm%u_rad,qd%u_rad_s,u%u,mode%u,qd_d%u_rad_s",
                    j, j, j, j, j, j, j, j);
        }
        if (h->app.cfg.n_joints > 2u) {
            fprintf(h->log, ",tip_z_m,tip_phi_rad,x_d1,x_d2,x_d3,x_d4,x_c1,x_c2,x_c3,x_c4,"
                            "e_c1,e_c2,e_c3,e_c4,dist_c_m,clik_status");
        }
        const int np = h->plant.cfg.camera.enabled ? h->plant.cfg.camera.n_points : 0;
        for (int i = 1; i <= np; ++i) { /* the camera's image, as it sends it */
            fprintf(h->log, ",cam_s%d_x,cam_s%d_y,cam_s%d_status", i, i, i);
        }
        fputc('\n', h->log);
    }
}

/* The columns of a controller of more than two joints (harness.h), after clearance_m. */
static void harness_log_more(harness_t *h, const double e[APP_MAX_JOINTS])
{
    const app_monitor_t *m = &h->app.mon;
    for (unsigned j = 2u; j < h->app.cfg.n_joints; ++j) {
        fprintf(h->log, ",%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%u,%.9g", (double)m->q_d_rad[j],
                h->sens.truth.q_rad[j], e[j], (double)m->q_rad[j], (double)m->qd_rad_s[j],
                (double)h->cmd.u[j], (unsigned)h->cmd.mode[j], (double)m->qd_d_rad_s[j]);
    }
    fprintf(h->log, ",%.9g,%.9g", h->sens.truth.tip_z_m, h->sens.truth.tip_phi_rad);
    for (unsigned i = 0; i < APP_TASK_MAX; ++i) {
        fprintf(h->log, ",%.9g", (double)m->task_d[i]);
    }
    for (unsigned i = 0; i < APP_TASK_MAX; ++i) {
        fprintf(h->log, ",%.9g", (double)m->task[i]);
    }
    for (unsigned i = 0; i < APP_TASK_MAX; ++i) {
        fprintf(h->log, ",%.9g", (double)m->task_e[i]);
    }
    fprintf(h->log, ",%.9g,%u", (double)m->task_dist_m, (unsigned)m->task_status);
    const int np = h->plant.cfg.camera.enabled ? h->plant.cfg.camera.n_points : 0;
    for (int i = 0; i < np && i < CAMERA_MAX_POINTS; ++i) {
        fprintf(h->log, ",%.9g,%.9g,%u", h->sens.camera.s[i][0], h->sens.camera.s[i][1],
                (unsigned)h->sens.camera.status[i]);
    }
}

/* The true velocity error along x_c of the interaction laws (9.3, 9.10): sdot_d of the law's path
 * minus the true tip velocity J(q) qdot (plant truth q, dq through the arm kinematics of the
 * controller's arm2 model, whose geometry the scenarios share with the plant) along x_c. 0 for
 * the other laws. */
static double e_nu_true(const harness_t *h)
{
    const app_ctl_state_t *cs = &h->app.cs;
    if (h->app.cfg.ctl != app_ctl_impedance && h->app.cfg.ctl != app_ctl_hybrid) {
        return 0.0;
    }
    const float q[2] = {(float)h->sens.truth.q_rad[0], (float)h->sens.truth.q_rad[1]};
    arm2_mat2_f32_t j;
    arm2_jacobian_f32(&cs->arm, q, &j);
    const traj_point_f32_t sp =
        traj_trap_f32_eval(&cs->ix.path, h->app.mon.t_s - h->app.cfg.ix.path_t0_s);
    double v_xc = 0.0;
    for (unsigned i = 0; i < 2u; ++i) {
        v_xc += ((double)j.m[i][0] * h->sens.truth.dq_rad_s[0] +
                 (double)j.m[i][1] * h->sens.truth.dq_rad_s[1]) *
                (double)cs->ix.xc[i];
    }
    return (double)sp.qd_rad_s - v_xc;
}

/* The desired tip position of the laws that have one (9.3/9.10: their path; 8.15/8.16: their
 * tip reference), base frame; zeros for the other laws. */
static const float *tip_desired(const harness_t *h)
{
    static const float none[2] = {0.0f, 0.0f};
    const app_ctl_kind_t k = h->app.cfg.ctl;
    if (k == app_ctl_impedance || k == app_ctl_hybrid) {
        return h->app.cs.ix.p_d_m;
    }
    if (k == app_ctl_op_pd_gravity || k == app_ctl_op_inverse_dynamics) {
        return h->app.cs.op.p_d_m;
    }
    return none;
}

void harness_track(harness_t *h, double e[APP_MAX_JOINTS])
{
    const app_monitor_t *m = &h->app.mon;
    const unsigned n = h->app.cfg.n_joints;
    for (unsigned j = 0; j < n; ++j) {
        e[j] = (double)m->q_d_rad[j] - h->sens.truth.q_rad[j];
    }
    if ((double)m->t_s >= h->stats_from_s) {
        harness_stats_t *st = &h->stats;
        st->periods++;
        for (unsigned j = 0; j < n; ++j) {
            st->sum_sq_e[j] += e[j] * e[j];
            if (fabs(e[j]) > st->max_abs_e[j]) {
                st->max_abs_e[j] = fabs(e[j]);
            }
            if (fabs((double)h->cmd.u[j]) > st->max_abs_u[j]) {
                st->max_abs_u[j] = fabs((double)h->cmd.u[j]);
            }
        }
    }
}

void harness_step(harness_t *h)
{
    plant_sense(&h->plant, &h->sens);
    wire_state_t *s = &h->state;
    s->seq = h->cycle;
    s->cmd_seq = h->cmd.seq;
    /* the simulator process's mapping (host_sim/plant_wire.h): lockstep == harness */
    plant_wire_state(&h->plant, &h->sens, s);
    (void)cycle_offer_state(&h->cyc, s);
    const cycle_in_t cin = {h->cycle, 1u, 0u};
    cycle_step(&h->cyc, &h->app, &cin, &h->cmd, NULL);

    plant_input_t in;
    (void)plant_wire_input(&h->plant, &h->cmd, &in); /* counted in plant.err.cmd_rejected */

    const app_monitor_t *m = &h->app.mon;
    double e[APP_MAX_JOINTS] = {0.0};
    harness_track(h, e);
    if (h->log != NULL) {
        fprintf(h->log, "%.6g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%u,%u,"
                        "%.9g,%.9g,%u",
                (double)h->cycle * h->plant.cfg.period_s, (double)m->q_d_rad[0],
                (double)m->q_d_rad[1], h->sens.truth.q_rad[0], h->sens.truth.q_rad[1], e[0], e[1], (double)m->q_rad[0],
                (double)m->q_rad[1], (double)m->qd_rad_s[0], (double)m->qd_rad_s[1],
                (double)h->cmd.u[0], (double)h->cmd.u[1], (unsigned)h->cmd.mode[0],
                (unsigned)h->cmd.mode[1], h->sens.truth.tau_nm[0], h->sens.truth.tau_nm[1],
                (unsigned)h->app.fault_bits);
        /* Task-space, base and current-loop columns (plant truth and the laws' monitors). */
        const app_ctl_state_t *cs = &h->app.cs;
        fprintf(h->log, ",%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,"
                        "%.9g,%.9g,%.9g,%.9g",
                h->sens.truth.tip_m[0], h->sens.truth.tip_m[1], h->sens.truth.f_tip_n[0],
                h->sens.truth.f_tip_n[1], (double)cs->ix.e_c_m[0], (double)cs->ix.e_c_m[1],
                (double)cs->ix.e_nu_m_s, (double)cs->ix.lambda_n, h->sens.truth.pose[0],
                h->sens.truth.pose[1], h->sens.truth.pose[2], (double)cs->base.odom.pose.x_m,
                (double)cs->base.odom.pose.y_m, (double)cs->base.odom.pose.theta_rad,
                (double)cs->base.v_m_s, (double)cs->base.w_rad_s, h->sens.truth.i_a_a[0],
                (double)cs->cur.v_ref_v);
        /* Appended columns (keep the ones above in place: tests compare them by name): the
         * model-based laws' payload estimate (8.14 adapts it) and the true joint speeds. */
        fprintf(h->log, ",%.9g,%.9g,%.9g,%.9g", (double)cs->mb.m_load_hat_kg,
                h->sens.truth.dq_rad_s[0], h->sens.truth.dq_rad_s[1], e_nu_true(h));
        const float *p_d = tip_desired(h);
        fprintf(h->log, ",%.9g,%.9g,%.9g,%.9g,%.9g,%.9g,%.9g", (double)p_d[0], (double)p_d[1],
                (double)m->qd_d_rad_s[0], (double)m->qd_d_rad_s[1], (double)m->qdd_d_rad_s2[0],
                (double)m->qdd_d_rad_s2[1], h->sens.truth.clearance_m);
        if (h->app.cfg.n_joints > 2u) {
            harness_log_more(h, e);
        }
        fputc('\n', h->log);
    }
    plant_step(&h->plant, &in);
    h->cycle++;
}

void harness_run(harness_t *h, double duration_s)
{
    /* One period = the plant's period_s (1 ms except on fast inner-loop benches, 5.3). */
    const long n = lround(duration_s / h->plant.cfg.period_s);
    for (long k = 0; k < n; ++k) {
        harness_step(h);
    }
}

double harness_rms_e(const harness_t *h, unsigned j)
{
    if (j >= h->app.cfg.n_joints || h->stats.periods == 0u) {
        return 0.0;
    }
    return sqrt(h->stats.sum_sq_e[j] / (double)h->stats.periods);
}

void harness_print_summary(const harness_t *h, FILE *out)
{
    const app_err_t *e = &h->app.err;
    fprintf(out, "controller %s, %u periods (%.3f s)\n", app_ctl_name(h->app.cfg.ctl),
            (unsigned)h->cycle, (double)h->cycle * h->plant.cfg.period_s);
    for (unsigned j = 0; j < h->app.cfg.n_joints; ++j) {
        if ((((unsigned)h->app.cfg.joint_mask >> j) & 1u) == 0u) {
            continue;
        }
        fprintf(out, "joint %u: rms e %.6g rad, max |e| %.6g rad, max |u| %.6g\n", j + 1u,
                harness_rms_e(h, j), h->stats.max_abs_e[j], h->stats.max_abs_u[j]);
    }
    fprintf(out,
            "app: u_sat %u, integ_hold %u, nonfinite %u, enc_jump %u, fault_periods %u, "
            "q_overflow %u, fault_bits 0x%x\n",
            (unsigned)e->u_sat, (unsigned)e->integ_hold, (unsigned)e->nonfinite,
            (unsigned)e->enc_jump, (unsigned)e->fault_periods, (unsigned)e->q_overflow,
            (unsigned)h->app.fault_bits);
    if (h->plant.cfg.obst.robot != obst_robot_none) {
        fprintf(out, "clearance: min %.6g m over the run (plant truth, %d obstacles)\n",
                h->plant.clearance_min_m, h->plant.cfg.obst.n);
    }
    fprintf(out, "plant: bad_input_mode %u, bad_input_value %u, non_finite %u, cmd_rejected %u\n",
            (unsigned)h->plant.err.bad_input_mode, (unsigned)h->plant.err.bad_input_value,
            (unsigned)h->plant.err.non_finite, (unsigned)h->plant.err.cmd_rejected);
}

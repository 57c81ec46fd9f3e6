/* log.c - see log.h. */
#include "host_sim/log.h"

#include "host_sim/plant_wire.h"

static const char header[] =
    "t_s,q1_rad,q2_rad,dq1_rad_s,dq2_rad_s,tau1_nm,tau2_nm,u1,u2,ia1_a,ia2_a,tip_x_m,tip_y_m,"
    "f_x_n,f_y_n,x_m,y_m,theta_rad,enc1_gray,enc2_gray,incr1_counts,incr2_counts,"
    "wheel_l_counts,wheel_r_counts,force_x_raw,force_y_raw,clearance_m";

/* The columns after clearance_m of a kind with more than two joints (log.h). */
static const char header_n[] = ",q%d_rad,dq%d_rad_s,u%d,enc%d_gray,incr%d_counts,tau%d_nm";
static const char header_pose[] = ",tip_z_m,tip_phi_rad";

const char *log_header(void) { return header; }

size_t log_header_cfg(const plant_config_t *cfg, char *buf, size_t len)
{
    const int n_joints = plant_kind_joints(cfg->kind);
    size_t at = 0u;
    int n = snprintf(buf, len, "%s", header);
    for (int j = 3; n >= 0 && (size_t)n < len - at && j <= n_joints && j <= PLANT_MAX_ACT; ++j) {
        at += (size_t)n;
        n = snprintf(buf + at, len - at, header_n, j, j, j, j, j, j);
    }
    if (n >= 0 && (size_t)n < len - at && n_joints > 2) {
        at += (size_t)n;
        n = snprintf(buf + at, len - at, "%s", header_pose);
    }
    if (n >= 0 && (size_t)n < len - at && cfg->camera.enabled) {
        at += (size_t)n;
        n = snprintf(buf + at, len - at, ",cam_frame");
        for (int i = 1; n >= 0 && (size_t)n < len - at && i <= cfg->camera.n_points; ++i) {
            at += (size_t)n;
            n = snprintf(buf + at, len - at, ",cam_s%d_x,cam_s%d_y,cam_s%d_status,cam_z%d_m", i, i,
                         i, i);
        }
    }
    return (n < 0 || (size_t)n >= len - at) ? 0u : at + (size_t)n;
}

int log_open(simlog_t *self, const char *path, const plant_config_t *cfg)
{
    char head[LOG_ROW_MAX];
    if (log_header_cfg(cfg, head, sizeof head) == 0u) {
        return -1;
    }
    if (path[0] == '-' && path[1] == '\0') {
        self->f = stdout;
        self->owns = 0;
    } else {
        self->f = fopen(path, "w");
        self->owns = 1;
        if (self->f == NULL) {
            return -1;
        }
    }
    return fprintf(self->f, "%s\n", head) < 0 ? -1 : 0;
}

size_t log_format_row(const plant_sensors_t *s, char *buf, size_t len)
{
    const int n = snprintf(
        buf, len,
        "%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,%.17g,"
        "%.17g,%.17g,%.17g,%.17g,%u,%u,%ld,%ld,%ld,%ld,%ld,%ld,%.17g\n",
        s->truth.t_s, s->truth.q_rad[0], s->truth.q_rad[1], s->truth.dq_rad_s[0],
        s->truth.dq_rad_s[1], s->truth.tau_nm[0], s->truth.tau_nm[1], s->truth.u[0],
        s->truth.u[1], s->truth.i_a_a[0], s->truth.i_a_a[1], s->truth.tip_m[0],
        s->truth.tip_m[1], s->truth.f_tip_n[0], s->truth.f_tip_n[1], s->truth.pose[0],
        s->truth.pose[1], s->truth.pose[2], (unsigned)(s->enc_gray[0] & 0xFFFFu),
        (unsigned)(s->enc_gray[1] & 0xFFFFu), (long)plant_wire_counter_i32(s->enc_incr_counts[0]),
        (long)plant_wire_counter_i32(s->enc_incr_counts[1]),
        (long)plant_wire_counter_i32(s->wheel_counts[0]),
        (long)plant_wire_counter_i32(s->wheel_counts[1]), (long)s->force_raw[0], (long)s->force_raw[1],
        s->truth.clearance_m);
    if (n < 0 || (size_t)n >= len) {
        return 0u;
    }
    size_t at = (size_t)n - 1u; /* before the '\n' */
    for (int j = 2; j < s->n_joints && j < PLANT_MAX_ACT; ++j) {
        const int m = snprintf(buf + at, len - at, ",%.17g,%.17g,%.17g,%u,%ld,%.17g\n",
                               s->truth.q_rad[j], s->truth.dq_rad_s[j], s->truth.u[j],
                               (unsigned)(s->enc_gray[j] & 0xFFFFu),
                               (long)plant_wire_counter_i32(s->enc_incr_counts[j]),
                               s->truth.tau_nm[j]);
        if (m < 0 || (size_t)m >= len - at) {
            return 0u;
        }
        at += (size_t)m - 1u;
    }
    if (s->n_joints > 2) {
        const int m = snprintf(buf + at, len - at, ",%.17g,%.17g\n", s->truth.tip_z_m,
                               s->truth.tip_phi_rad);
        if (m < 0 || (size_t)m >= len - at) {
            return 0u;
        }
        at += (size_t)m - 1u;
    }
    if (s->camera_points > 0) {
        const int m = snprintf(buf + at, len - at, ",%u\n", (unsigned)s->camera.frame);
        if (m < 0 || (size_t)m >= len - at) {
            return 0u;
        }
        at += (size_t)m - 1u;
    }
    for (int i = 0; i < s->camera_points && i < CAMERA_MAX_POINTS; ++i) {
        const int m = snprintf(buf + at, len - at, ",%.17g,%.17g,%u,%.17g\n", s->camera.s[i][0],
                               s->camera.s[i][1], (unsigned)s->camera.status[i],
                               s->camera.z_c_m[i]);
        if (m < 0 || (size_t)m >= len - at) {
            return 0u;
        }
        at += (size_t)m - 1u;
    }
    return at + 1u;
}

int log_row(simlog_t *self, const plant_sensors_t *s)
{
    char row[LOG_ROW_MAX];
    const size_t n = log_format_row(s, row, sizeof row);
    return (n == 0u || fputs(row, self->f) < 0) ? -1 : 0;
}

int log_close(simlog_t *self)
{
    int rc = 0;
    if (self->f == NULL) {
        return 0;
    }
    if (fflush(self->f) != 0 || ferror(self->f)) {
        rc = -1;
    }
    if (self->owns && fclose(self->f) != 0) {
        rc = -1;
    }
    self->f = NULL;
    return rc;
}

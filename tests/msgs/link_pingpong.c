/*
 * tests/msgs/link_pingpong.c - command/state ping-pong through the link layer (msgs/link/link.h).
 * Built and run by tests/integration/test_link_lcm.sh inside a private network namespace.
 *
 *   link_pingpong URL N [--period-us P] [--priority P] [--cpu N] [--plant-cpu N] [--joints J]
 *                                fork a plant; N measured exchanges; print RTT p50/p99
 *       --period-us P            paced: exchange k starts at the absolute deadline t0 + k P
 *                                (rt_sleep_until), both processes idle in between, as the full
 *                                stack at 1 kHz (P = 1000); default 0: back to back
 *       --priority P             SCHED_FIFO priority of the controller side (rt_setup, with
 *                                mlockall), 0 = don't ask (default 0)
 *       --cpu N, --plant-cpu N   pin the controller side / the plant to CPU N (rt_pin_cpu)
 *       --joints J               both links opened for J joints (link_open_joints, 1..4; default
 *                                2: link_open), every message carrying J joints
 *   link_pingpong --open URL [J] just open as controller (for J joints, default 2): print the
 *                                error line and exit 2 on failure
 *
 * Checks (exit 1 on any failure):
 *  - every state answers the command just sent (cmd_seq) and carries the values the plant derives
 *    from that command (exact: integers, and float u passed through unchanged on LCM);
 *  - every measured exchange has E2E status ok and nothing was rejected;
 *  - (lcm:// with 2 joints only) fault injection: after the exchanges the controller publishes one repeated and
 *    one corrupted command straight through LCM; the plant must count exactly one repeated and one
 *    wrong_crc, and get the next real command as usable.
 */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/wait.h>
#include <unistd.h>

#include "msgs/host/rt.h"
#include "msgs/link/link.h"

#ifndef LINK_NO_LCM
#include <lcm/lcm.h>
#include "robot_joint_cmd_t.h"
#endif

#define STOP_FLAGS 0x03u
#define WARMUP_TRIES 400

static unsigned n_joints = WIRE_N_JOINTS; /* --joints: set once in main before the fork */

static float u_of(uint32_t seq, unsigned j)
{
    return (float)(int32_t)(seq % 2001u) * 0.5f - 500.0f + (float)j; /* exact in float */
}

static void make_cmd(wire_cmd_t *c, uint32_t seq, uint8_t flags)
{
    unsigned j;
    memset(c, 0, sizeof *c);
    c->seq = seq;
    c->n_joints = (uint8_t)n_joints;
    for (j = 0u; j < n_joints; j++) {
        c->mode[j] = (uint8_t)((seq + j) % 4u);
        c->u[j] = u_of(seq, j);
    }
    c->flags = flags;
    c->t_send_ns = link_now_ns();
}

static int cmd_ok(const wire_cmd_t *c)
{
    unsigned j;
    if (c->n_joints != n_joints) {
        return 0;
    }
    for (j = n_joints; j < WIRE_MAX_JOINTS; j++) {
        if (c->mode[j] != 0u || c->u[j] > 0.0f || c->u[j] < 0.0f) {
            return 0;
        }
    }
    for (j = 0u; j < n_joints; j++) {
        float d = c->u[j] - u_of(c->seq, j);
        if (c->mode[j] != (uint8_t)((c->seq + j) % 4u) || d > 0.0005f || d < -0.0005f) {
            return 0;
        }
    }
    return 1;
}

static int plant(const char *url, int expect_faults)
{
    link_t l;
    char err[256];
    unsigned bad = 0u;
    if (link_open_joints(&l, url, link_role_plant, n_joints, err, sizeof err) != 0) {
        fprintf(stderr, "plant: %s\n", err);
        return 2;
    }
    for (;;) {
        wire_cmd_t c;
        wire_state_t s;
        link_rx_info_t info;
        unsigned j;
        link_result_t r = link_recv_cmd(&l, &c, 3000000, &info);
        if (r != link_ok) {
            fprintf(stderr, "plant: no command within 3 s (%d)\n", (int)r);
            link_close(&l);
            return 1;
        }
        if (!cmd_ok(&c)) {
            bad++;
        }
        if (c.flags == STOP_FLAGS) {
            const link_stats_t *st = link_get_stats(&l);
            int fail = bad != 0u;
            if (expect_faults &&
                (st->e2e[e2e_status_repeated] != 1u || st->e2e[e2e_status_wrong_crc] != 1u ||
                 info.rejected != 2u || !e2e_status_usable(info.e2e))) {
                fail = 1;
            }
            printf("plant: received %u, repeated %u, wrong_crc %u, rejected before stop %u, "
                   "bad contents %u\n", (unsigned)st->received, (unsigned)st->e2e[e2e_status_repeated],
                   (unsigned)st->e2e[e2e_status_wrong_crc], (unsigned)info.rejected, bad);
            fflush(stdout);
            link_close(&l);
            return fail;
        }
        memset(&s, 0, sizeof s);
        s.seq = c.seq + 7u;
        s.cmd_seq = c.seq;
        s.t_cmd_rx_ns = info.rx_ns;
        s.n_joints = (uint8_t)n_joints;
        for (j = 0u; j < n_joints; j++) {
            s.enc_gray[j] = (uint16_t)((c.seq ^ (c.seq >> 1)) + j);
            s.enc_incr_counts[j] = (int32_t)(c.seq % 30000u) * (j % 2u == 0u ? 1 : -1);
        }
        for (j = 0u; j < WIRE_N_JOINTS; j++) {
            s.wheel_counts[j] = (int32_t)(c.seq % 1000u);
            s.force_raw[j] = (int16_t)(c.seq % 2000u);
        }
        s.status = (uint16_t)(c.seq & 0x1Fu);
        s.t_send_ns = link_now_ns();
        if (link_send_state(&l, &s) != link_ok) {
            fprintf(stderr, "plant: send failed\n");
        }
    }
}

static int state_ok(const wire_state_t *s, uint32_t seq)
{
    unsigned j;
    for (j = 0u; j < WIRE_MAX_JOINTS; j++) {
        const int used = j < n_joints;
        if (s->enc_gray[j] != (used ? (uint16_t)((seq ^ (seq >> 1)) + j) : 0u) ||
            s->enc_incr_counts[j] != (used ? (int32_t)(seq % 30000u) * (j % 2u == 0u ? 1 : -1) : 0)) {
            return 0;
        }
    }
    return s->cmd_seq == seq && s->n_joints == n_joints &&
           s->wheel_counts[0] == (int32_t)(seq % 1000u) && s->force_raw[1] == (int16_t)(seq % 2000u) &&
           s->status == (uint16_t)(seq & 0x1Fu) && s->t_send_ns >= s->t_cmd_rx_ns;
}

static int cmp_u64(const void *a, const void *b)
{
    uint64_t x = *(const uint64_t *)a, y = *(const uint64_t *)b;
    return x < y ? -1 : (x > y ? 1 : 0);
}

#ifndef LINK_NO_LCM
/* Publish a command straight through LCM with counter `counter`, CRC right or deliberately wrong. */
static int inject(const char *provider, uint32_t seq, int8_t counter, int corrupt)
{
    lcm_t *lc = lcm_create(provider);
    robot_joint_cmd_t m;
    uint8_t buf[256];
    wire_cmd_t c;
    int n, rc;
    unsigned j;
    if (lc == NULL) {
        return -1;
    }
    make_cmd(&c, seq, 0u);
    memset(&m, 0, sizeof m);
    m.seq = (int32_t)seq;
    m.t_send_ns = (int64_t)c.t_send_ns;
    for (j = 0u; j < WIRE_N_JOINTS; j++) {
        m.mode[j] = (int8_t)c.mode[j];
        m.u[j] = c.u[j];
    }
    m.e2e_counter = counter;
    n = robot_joint_cmd_t_encode(buf, 0, (int)sizeof buf, &m);
    m.crc = (int32_t)e2e_crc32(buf, (size_t)n);
    if (corrupt) {
        m.u[0] += 1.0f; /* a field changed after the CRC was computed */
    }
    rc = robot_joint_cmd_t_publish(lc, LINK_CHANNEL_CMD, &m);
    lcm_destroy(lc);
    return rc;
}
#endif

int main(int argc, char **argv)
{
    link_t l;
    char err[256];
    const char *url;
    unsigned n, i, ok = 0u, warm = 0u;
    uint64_t *rtt;
    uint32_t seq = 0u;
    pid_t pid;
    int status = 0, fail = 0, is_lcm, a;
    long period_us = 0, prio = 0, cpu = -1, plant_cpu = -1, joints = WIRE_N_JOINTS;
    uint64_t deadline;
    if ((argc == 3 || argc == 4) && strcmp(argv[1], "--open") == 0) {
        const unsigned nj = argc == 4 ? (unsigned)strtoul(argv[3], NULL, 10) : WIRE_N_JOINTS;
        if (link_open_joints(&l, argv[2], link_role_controller, nj, err, sizeof err) != 0) {
            printf("%s\n", err);
            return 2;
        }
        link_close(&l);
        printf("opened %s\n", argv[2]);
        return 0;
    }
    for (a = 3; a + 1 < argc; a += 2) {
        char *end;
        const long v = strtol(argv[a + 1], &end, 10);
        long *dst = strcmp(argv[a], "--period-us") == 0 ? &period_us
                    : strcmp(argv[a], "--priority") == 0 ? &prio
                    : strcmp(argv[a], "--cpu") == 0     ? &cpu
                    : strcmp(argv[a], "--plant-cpu") == 0 ? &plant_cpu
                    : strcmp(argv[a], "--joints") == 0  ? &joints
                                                         : NULL;
        if (dst == NULL || end == argv[a + 1] || *end != '\0' || v < 0 || v > 1000000) {
            break;
        }
        *dst = v;
    }
    if (argc < 3 || a != argc || joints < 1 || joints > WIRE_MAX_JOINTS) {
        fprintf(stderr, "usage: %s URL N [--period-us P] [--priority P] [--cpu N] [--plant-cpu N]"
                        " [--joints 1..4] | --open URL [JOINTS]\n", argv[0]);
        return 2;
    }
    n_joints = (unsigned)joints;
    url = argv[1];
    n = (unsigned)strtoul(argv[2], NULL, 10);
    is_lcm = strncmp(url, "lcm://", 6u) == 0;
    /* Fork before opening: a forked copy of an LCM udpm socket shares its multicast membership,
     * and the child closing it would drop the parent's. */
    pid = fork();
    if (pid == 0) {
        if (plant_cpu >= 0 && rt_pin_cpu((int)plant_cpu) != 0) {
            fprintf(stderr, "plant: CPU %ld affinity refused\n", plant_cpu);
        }
        _exit(plant(url, is_lcm && n_joints == WIRE_N_JOINTS));
    }
    if (link_open_joints(&l, url, link_role_controller, n_joints, err, sizeof err) != 0) {
        printf("%s\n", err);
        (void)waitpid(pid, &status, 0);
        return 2;
    }
    rtt = calloc(n + 1u, sizeof *rtt);
    if (cpu >= 0 && rt_pin_cpu((int)cpu) != 0) {
        fprintf(stderr, "CPU %ld affinity refused\n", cpu);
    }
    if (prio > 0) {
        rt_grant_t g;
        rt_setup((int)prio, &g);
        if (!g.fifo_granted) {
            fprintf(stderr, "SCHED_FIFO priority %ld refused: running SCHED_OTHER\n", prio);
        }
    }
    /* Warm-up: the plant's subscription may not exist yet; repeat until one state comes back. */
    for (warm = 0u; warm < WARMUP_TRIES; warm++) {
        wire_cmd_t c;
        wire_state_t s;
        make_cmd(&c, seq, 0u);
        (void)link_send_cmd(&l, &c);
        /* any warm-up command's answer proves the path: on a loaded host (a 1-vCPU TCG guest) an
         * answer can take longer than the window and arrive during the next one */
        if (link_recv_state(&l, &s, 20000, NULL) == link_ok && s.cmd_seq <= seq) {
            seq++;
            break;
        }
        seq++;
    }
    if (warm == WARMUP_TRIES) {
        fprintf(stderr, "no state within %d warm-up commands\n", WARMUP_TRIES);
        fail = 1;
    }
    deadline = link_now_ns();
    for (i = 0u; i < n && warm < WARMUP_TRIES; i++, seq++) {
        wire_cmd_t c;
        wire_state_t s;
        link_rx_info_t info;
        link_result_t r;
        if (period_us > 0) {
            deadline += (uint64_t)period_us * 1000u;
            while (rt_sleep_until(deadline) == EINTR) {
            }
        }
        make_cmd(&c, seq, 0u);
        if (link_send_cmd(&l, &c) != link_ok) {
            fail = 1;
            break;
        }
        do { /* a late answer to an earlier warm-up command is skipped */
            r = link_recv_state(&l, &s, 200000, &info);
        } while (r == link_ok && s.cmd_seq != seq && (int32_t)(seq - s.cmd_seq) > 0);
        if (r != link_ok || !state_ok(&s, seq) || info.e2e != e2e_status_ok || info.rejected != 0u) {
            fprintf(stderr, "exchange %u: result %d, cmd_seq %u (want %u), e2e %s, rejected %u\n", i,
                    (int)r, (unsigned)s.cmd_seq, (unsigned)seq, e2e_status_name(info.e2e),
                    (unsigned)info.rejected);
            fail = 1;
            continue;
        }
        rtt[ok++] = info.rx_ns - c.t_send_ns;
    }
#ifndef LINK_NO_LCM
    if (is_lcm && n_joints == WIRE_N_JOINTS) {
        const char *provider = url[6] != '\0' ? url + 6 : LINK_DEFAULT_LCM_URL;
        /* The plant's last valid counter is that of command seq-1, i.e. (seq-1) mod 15. */
        int8_t last = (int8_t)((seq - 1u) % 15u);
        if (inject(provider, seq - 1u, last, 0) != 0 || inject(provider, seq, (int8_t)((last + 1) % 15), 1) != 0) {
            fprintf(stderr, "inject failed\n");
            fail = 1;
        }
        usleep(20000);
    }
#endif
    {
        wire_cmd_t c;
        make_cmd(&c, seq, STOP_FLAGS);
        (void)link_send_cmd(&l, &c);
    }
    (void)waitpid(pid, &status, 0);
    if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
        fprintf(stderr, "plant failed (status %d)\n", status);
        fail = 1;
    }
    qsort(rtt, ok, sizeof *rtt, cmp_u64);
    if (ok > 0u) {
        printf("link_pingpong %s%s, %u joints: %u/%u ok after %u warm-up, rtt p50 %.1f us, p99 %.1f us, max %.1f us\n",
               url, period_us > 0 ? " (paced)" : "", n_joints, ok, n, warm, (double)rtt[ok / 2u] / 1e3, (double)rtt[(ok * 99u) / 100u] / 1e3,
               (double)rtt[ok - 1u] / 1e3);
    }
    if (ok != n) {
        fail = 1;
    }
    free(rtt);
    link_close(&l);
    printf("link_pingpong: %s\n", fail ? "FAIL" : "PASS");
    return fail;
}

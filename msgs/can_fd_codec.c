/* msgs/can_fd_codec.c - see can_fd_codec.h for the contract and docs/wire.md for the design. */
#include "msgs/can_fd_codec.h"

#include <string.h>

#include "robot.h"
#include "robot_fd.h"

/* The DBC is the source of truth; these checks fail the build if it drifts from this code. */
typedef char check_fd_ids[(ROBOT_FD_CMD_N1_FRAME_ID == 0xC1u && ROBOT_FD_CMD_N3_FRAME_ID == 0xC3u &&
                           ROBOT_FD_CMD_N4_FRAME_ID == 0xC4u && ROBOT_FD_STATE_N1_FRAME_ID == 0xD1u &&
                           ROBOT_FD_STATE_N3_FRAME_ID == 0xD3u &&
                           ROBOT_FD_STATE_N4_FRAME_ID == 0xD4u) ? 1 : -1];
typedef char check_fd_max[(WIRE_MAX_JOINTS == 4 && ROBOT_FD_STATE_N4_LENGTH <= CAN_FD_MAX_LEN) ? 1 : -1];

/* Per joint count 0..WIRE_MAX_JOINTS: ids and lengths (0: not carried in FD frames). */
static const uint32_t cmd_ids[WIRE_MAX_JOINTS + 1] = {0u, ROBOT_FD_CMD_N1_FRAME_ID, 0u,
                                                      ROBOT_FD_CMD_N3_FRAME_ID, ROBOT_FD_CMD_N4_FRAME_ID};
static const uint32_t state_ids[WIRE_MAX_JOINTS + 1] = {0u, ROBOT_FD_STATE_N1_FRAME_ID, 0u,
                                                        ROBOT_FD_STATE_N3_FRAME_ID,
                                                        ROBOT_FD_STATE_N4_FRAME_ID};
static const uint8_t cmd_lens[WIRE_MAX_JOINTS + 1] = {0u, ROBOT_FD_CMD_N1_LENGTH, 0u,
                                                      ROBOT_FD_CMD_N3_LENGTH, ROBOT_FD_CMD_N4_LENGTH};
static const uint8_t state_lens[WIRE_MAX_JOINTS + 1] = {0u, ROBOT_FD_STATE_N1_LENGTH, 0u,
                                                        ROBOT_FD_STATE_N3_LENGTH,
                                                        ROBOT_FD_STATE_N4_LENGTH};

int can_fd_carries(unsigned n_joints)
{
    return n_joints <= (unsigned)WIRE_MAX_JOINTS && cmd_ids[n_joints] != 0u;
}

uint32_t can_fd_cmd_id(unsigned n_joints)
{
    return can_fd_carries(n_joints) ? cmd_ids[n_joints] : 0u;
}

uint32_t can_fd_state_id(unsigned n_joints)
{
    return can_fd_carries(n_joints) ? state_ids[n_joints] : 0u;
}

unsigned can_fd_cmd_len(unsigned n_joints)
{
    return can_fd_carries(n_joints) ? cmd_lens[n_joints] : 0u;
}

unsigned can_fd_state_len(unsigned n_joints)
{
    return can_fd_carries(n_joints) ? state_lens[n_joints] : 0u;
}

static unsigned count_of(const uint32_t *ids, uint32_t id)
{
    unsigned n;
    for (n = 1u; n <= (unsigned)WIRE_MAX_JOINTS; n++) {
        if (ids[n] != 0u && ids[n] == id) {
            return n;
        }
    }
    return 0u;
}

unsigned can_fd_cmd_count_of(uint32_t id)
{
    return count_of(cmd_ids, id);
}

unsigned can_fd_state_count_of(uint32_t id)
{
    return count_of(state_ids, id);
}

static void err_zero(can_codec_err_t *err)
{
    memset(err, 0, sizeof *err);
}

static int tx_init(can_fd_tx_t *self, unsigned n, uint32_t id, e2e_profile_t profile)
{
    err_zero(&self->err);
    self->n_joints = (uint8_t)n;
    return (e2e_tx_init_profile(&self->e2e, profile, (uint16_t)id) != 0 || !can_fd_carries(n)) ? -1 : 0;
}

static int rx_init(can_fd_rx_t *self, unsigned n, uint32_t id, e2e_profile_t profile, uint8_t max_delta)
{
    memset(self, 0, sizeof *self);
    self->n_joints = (uint8_t)n;
    return (e2e_rx_init_profile(&self->e2e, profile, (uint16_t)id, max_delta) != 0 ||
            !can_fd_carries(n)) ? -1 : 0;
}

int can_fd_cmd_tx_init(can_fd_tx_t *self, unsigned n_joints, e2e_profile_t profile)
{
    return tx_init(self, n_joints, can_fd_cmd_id(n_joints), profile);
}

int can_fd_state_tx_init(can_fd_tx_t *self, unsigned n_joints, e2e_profile_t profile)
{
    return tx_init(self, n_joints, can_fd_state_id(n_joints), profile);
}

int can_fd_cmd_rx_init(can_fd_rx_t *self, unsigned n_joints, e2e_profile_t profile,
                       uint8_t max_delta_counter)
{
    return rx_init(self, n_joints, can_fd_cmd_id(n_joints), profile, max_delta_counter);
}

int can_fd_state_rx_init(can_fd_rx_t *self, unsigned n_joints, e2e_profile_t profile,
                         uint8_t max_delta_counter)
{
    return rx_init(self, n_joints, can_fd_state_id(n_joints), profile, max_delta_counter);
}

/* E2E over a frame longer than a classic one, as e2e_p01/p02_protect and _check do over 8 bytes:
 * the CRC of the profile over (data id, bytes 1..len-1) (Profile 1: id low, id high first;
 * Profile 2: DataIDList[counter], the id's low byte, last), the counter in byte 1 bits 0-3. */
static uint8_t fd_crc(e2e_profile_t profile, uint16_t data_id, const uint8_t *data, unsigned len)
{
    uint8_t buf[CAN_FD_MAX_LEN + 2u];
    const uint8_t counter = (uint8_t)(data[1] & 0x0Fu);
    if (profile == e2e_profile_01) {
        buf[0] = (uint8_t)(data_id & 0xFFu);
        buf[1] = (uint8_t)(data_id >> 8);
        memcpy(&buf[2], &data[1], len - 1u);
        return e2e_crc8_j1850(buf, len + 1u);
    }
    memcpy(buf, &data[1], len - 1u);
    buf[len - 1u] = e2e_p02_data_id(data_id, counter);
    return e2e_crc8_h2f(buf, len);
}

static void protect(e2e_tx_t *e2e, can_fd_frame_t *f)
{
    const uint8_t counter = e2e_tx_next_counter(e2e);
    f->data[1] = (uint8_t)((f->data[1] & 0xF0u) | (counter & 0x0Fu));
    f->data[0] = fd_crc((e2e_profile_t)e2e->profile, e2e->data_id, f->data, f->len);
}

static int crc_ok(e2e_profile_t profile, uint32_t id, const can_fd_frame_t *f, unsigned len)
{
    return f->len == len && len >= 2u && fd_crc(profile, (uint16_t)id, f->data, len) == f->data[0];
}

void can_fd_cmd_encode(can_fd_tx_t *self, const wire_cmd_t *cmd, can_fd_frame_t *out)
{
    struct robot_fd_cmd_n4_t m;
    uint8_t *const mode[WIRE_MAX_JOINTS] = {&m.mode_0, &m.mode_1, &m.mode_2, &m.mode_3};
    int32_t *const u[WIRE_MAX_JOINTS] = {&m.u_0, &m.u_1, &m.u_2, &m.u_3};
    const uint8_t flags = (uint8_t)(cmd->flags & WIRE_CMD_FLAGS_MASK);
    unsigned j;
    memset(&m, 0, sizeof m);
    if (flags != cmd->flags) {
        self->err.bad_field++;
    }
    m.flags = flags;
    m.seq = cmd->seq;
    m.t_send_us = (uint16_t)((cmd->t_send_ns / 1000u) & 0xFFFFu);
    for (j = 0u; j < self->n_joints; j++) {
        uint8_t md = cmd->mode[j];
        if (md >= WIRE_MODE_COUNT) {
            self->err.bad_field++;
            md = (uint8_t)wire_mode_off;
        }
        *mode[j] = md;
        *u[j] = can_codec_u_to_raw(&self->err, cmd->u[j]);
    }
    memset(out, 0, sizeof *out);
    (void)robot_fd_cmd_n4_pack(out->data, &m, sizeof out->data);
    out->id = can_fd_cmd_id(self->n_joints);
    out->len = (uint8_t)can_fd_cmd_len(self->n_joints);
    memset(&out->data[out->len], 0, CAN_FD_MAX_LEN - out->len);
    protect(&self->e2e, out);
}

void can_fd_state_encode(can_fd_tx_t *self, const wire_state_t *state, can_fd_frame_t *out)
{
    struct robot_fd_state_n4_t m;
    uint16_t *const gray[WIRE_MAX_JOINTS] = {&m.enc_gray_0, &m.enc_gray_1, &m.enc_gray_2,
                                             &m.enc_gray_3};
    int16_t *const incr[WIRE_MAX_JOINTS] = {&m.enc_incr_0, &m.enc_incr_1, &m.enc_incr_2,
                                            &m.enc_incr_3};
    uint64_t delay_us = state->t_send_ns >= state->t_cmd_rx_ns
                            ? (state->t_send_ns - state->t_cmd_rx_ns) / 1000u : 0u;
    unsigned j;
    memset(&m, 0, sizeof m);
    if ((state->status & 0xFF00u) != 0u) {
        self->err.bad_field++;
    }
    if (state->t_send_ns < state->t_cmd_rx_ns || delay_us > 0xFFFFu) {
        self->err.saturated++;
        delay_us = delay_us > 0xFFFFu ? 0xFFFFu : delay_us;
    }
    m.status = (uint8_t)(state->status & 0xFFu);
    m.cmd_seq = (uint16_t)(state->cmd_seq & 0xFFFFu);
    m.t_send_us = (uint16_t)((state->t_send_ns / 1000u) & 0xFFFFu);
    m.plant_delay_us = (uint16_t)delay_us;
    m.wheel0 = can_codec_low16(state->wheel_counts[0]);
    m.wheel1 = can_codec_low16(state->wheel_counts[1]);
    m.force_x = state->force_raw[0];
    m.force_y = state->force_raw[1];
    for (j = 0u; j < self->n_joints; j++) {
        *gray[j] = state->enc_gray[j];
        *incr[j] = can_codec_low16(state->enc_incr_counts[j]);
    }
    memset(out, 0, sizeof *out);
    (void)robot_fd_state_n4_pack(out->data, &m, sizeof out->data);
    out->id = can_fd_state_id(self->n_joints);
    out->len = (uint8_t)can_fd_state_len(self->n_joints);
    memset(&out->data[out->len], 0, CAN_FD_MAX_LEN - out->len);
    protect(&self->e2e, out);
}

void can_fd_state_rx_set_cmd_seq_ref(can_fd_rx_t *self, uint32_t cmd_seq_ref)
{
    self->last_cmd_seq = cmd_seq_ref;
    self->have_seq_ref = 1u;
}

/* The checks both directions make before unpacking: whose frame, its length and E2E. The frame's
 * bytes from its length on are taken as 0 (its layout is the 4-joint one's first bytes). */
static can_codec_result_t judge(can_fd_rx_t *self, const uint32_t *ids, const uint8_t *lens,
                                const can_fd_frame_t *frame, uint8_t *buf, e2e_status_t *status)
{
    const unsigned other = count_of(ids, frame->id);
    e2e_status_t st;
    if (other == 0u) {
        return can_codec_not_ours;
    }
    if (other != self->n_joints) {
        if (!crc_ok((e2e_profile_t)self->e2e.profile, frame->id, frame, lens[other])) {
            return can_codec_not_ours;
        }
        self->other_count++;
        return can_codec_other_count;
    }
    if (frame->len != lens[other] || frame->len < 2u) {
        st = e2e_rx_update(&self->e2e, 0, 0u);
    } else {
        st = e2e_rx_update(&self->e2e, crc_ok((e2e_profile_t)self->e2e.profile, frame->id, frame,
                                              lens[other]), (uint8_t)(frame->data[1] & 0x0Fu));
    }
    if (status != NULL) {
        *status = st;
    }
    if (!e2e_status_usable(st)) {
        self->err.rejected++;
        return can_codec_rejected;
    }
    memset(buf, 0, CAN_FD_MAX_LEN);
    memcpy(buf, frame->data, frame->len);
    return can_codec_complete;
}

can_codec_result_t can_fd_cmd_put(can_fd_rx_t *self, const can_fd_frame_t *frame, uint64_t rx_ns,
                                  wire_cmd_t *out, e2e_status_t *status)
{
    struct robot_fd_cmd_n4_t m;
    uint8_t buf[CAN_FD_MAX_LEN];
    const can_codec_result_t r = judge(self, cmd_ids, cmd_lens, frame, buf, status);
    if (r != can_codec_complete) {
        return r;
    }
    (void)robot_fd_cmd_n4_unpack(&m, buf, CAN_FD_MAX_LEN);
    {
        const uint8_t mode[WIRE_MAX_JOINTS] = {m.mode_0, m.mode_1, m.mode_2, m.mode_3};
        const int32_t u[WIRE_MAX_JOINTS] = {m.u_0, m.u_1, m.u_2, m.u_3};
        unsigned j;
        memset(out, 0, sizeof *out);
        out->seq = m.seq;
        out->t_send_ns = can_codec_extend_us16(m.t_send_us, rx_ns);
        out->n_joints = self->n_joints;
        out->flags = m.flags;
        for (j = 0u; j < self->n_joints; j++) {
            /* the field has 8 bits: a mode beyond wire_mode_t (never sent) arrives as off */
            out->mode[j] = mode[j] < WIRE_MODE_COUNT ? mode[j] : (uint8_t)wire_mode_off;
            self->err.bad_field += mode[j] < WIRE_MODE_COUNT ? 0u : 1u;
            out->u[j] = robot_fd_cmd_n4_u_0_decode(u[j]);
        }
    }
    self->err.complete++;
    return can_codec_complete;
}

can_codec_result_t can_fd_state_put(can_fd_rx_t *self, const can_fd_frame_t *frame, uint64_t rx_ns,
                                    wire_state_t *out, e2e_status_t *status)
{
    struct robot_fd_state_n4_t m;
    uint8_t buf[CAN_FD_MAX_LEN];
    const can_codec_result_t r = judge(self, state_ids, state_lens, frame, buf, status);
    if (r != can_codec_complete) {
        return r;
    }
    (void)robot_fd_state_n4_unpack(&m, buf, CAN_FD_MAX_LEN);
    {
        const uint16_t gray[WIRE_MAX_JOINTS] = {m.enc_gray_0, m.enc_gray_1, m.enc_gray_2, m.enc_gray_3};
        const int16_t incr[WIRE_MAX_JOINTS] = {m.enc_incr_0, m.enc_incr_1, m.enc_incr_2, m.enc_incr_3};
        const int16_t wheel[WIRE_N_JOINTS] = {m.wheel0, m.wheel1};
        unsigned j;
        memset(out, 0, sizeof *out);
        out->seq = self->n_states++;
        out->cmd_seq = self->have_seq_ref != 0u ? can_codec_extend_u16(m.cmd_seq, self->last_cmd_seq)
                                                : m.cmd_seq;
        out->t_send_ns = can_codec_extend_us16(m.t_send_us, rx_ns);
        out->t_cmd_rx_ns = out->t_send_ns >= (uint64_t)m.plant_delay_us * 1000u
                               ? out->t_send_ns - (uint64_t)m.plant_delay_us * 1000u : 0u;
        out->n_joints = self->n_joints;
        out->status = m.status;
        out->force_raw[0] = m.force_x;
        out->force_raw[1] = m.force_y;
        for (j = 0u; j < (unsigned)WIRE_N_JOINTS; j++) {
            out->wheel_counts[j] = self->have_last != 0u
                                       ? can_codec_extend_s16(wheel[j], self->last_wheel[j]) : wheel[j];
            self->last_wheel[j] = out->wheel_counts[j];
        }
        for (j = 0u; j < self->n_joints; j++) {
            out->enc_gray[j] = gray[j];
            out->enc_incr_counts[j] = self->have_last != 0u
                                          ? can_codec_extend_s16(incr[j], self->last_incr[j]) : incr[j];
            self->last_incr[j] = out->enc_incr_counts[j];
        }
        self->last_cmd_seq = out->cmd_seq;
        self->have_seq_ref = 1u;
        self->have_last = 1u;
    }
    self->err.complete++;
    return can_codec_complete;
}

/* Bus time. Classic, 11-bit id, n data bytes (docs/wire.md): 44 + 8n frame bits + 3 interframe,
 * worst case floor((34 + 8n - 1) / 4) stuff bits over SOF..CRC.
 * CAN FD with BRS, 11-bit id (ISO 11898-1:2015), at the nominal rate: SOF, id 11, RRS, IDE, FDF,
 * res, BRS (17 bits), then CRC delimiter, ACK, ACK delimiter, EOF 7, interframe 3 (13 bits); at
 * the data rate: ESI, DLC 4, 8n data bits, stuff count 4, CRC 17 (n <= 16) or 21, and the fixed
 * stuff bits of the CRC field (one before the stuff count and one after every 4 bits: 6 or 7).
 * Worst-case dynamic stuffing (SOF to the end of the data): floor((17 - 1) / 4) = 4 bits at the
 * nominal rate and ceil((5 + 8n) / 4) at the data rate (an upper bound: a run may straddle BRS). */
uint32_t can_classic_frame_ns(unsigned dlc, int worst)
{
    const uint32_t bits = 47u + 8u * dlc + (worst ? (33u + 8u * dlc) / 4u : 0u);
    return bits * (1000000000u / CAN_FD_NOMINAL_BPS);
}

uint32_t can_fd_frame_ns(unsigned len, int worst)
{
    const uint32_t crc = len <= 16u ? 17u : 21u;
    const uint32_t fixed = len <= 16u ? 6u : 7u;
    const uint32_t nominal = 30u + (worst ? 4u : 0u);
    const uint32_t data = 5u + 8u * len + 4u + crc + fixed + (worst ? (5u + 8u * len + 3u) / 4u : 0u);
    return nominal * (1000000000u / CAN_FD_NOMINAL_BPS) + data * (1000000000u / CAN_FD_DATA_BPS);
}

uint32_t can_classic_period_ns(unsigned n_joints, int worst)
{
    /* a CMD and an ENC frame per joint, the two AUX frames (wheels, force, stamps) */
    return (2u * n_joints + 2u) * can_classic_frame_ns(CAN_CODEC_DLC, worst);
}

uint32_t can_fd_period_ns(unsigned n_joints, int worst)
{
    if (!can_fd_carries(n_joints)) {
        return can_classic_period_ns(n_joints, worst);
    }
    return can_fd_frame_ns(can_fd_cmd_len(n_joints), worst) +
           can_fd_frame_ns(can_fd_state_len(n_joints), worst);
}

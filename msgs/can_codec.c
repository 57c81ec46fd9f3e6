/* msgs/can_codec.c - see can_codec.h for the contract and docs/wire.md for the frame design. */
#include "msgs/can_codec.h"

#include <math.h>

#include "robot.h"

#define ID_CMD0 ROBOT_JOINT0_CMD_FRAME_ID
#define ID_CMD1 ROBOT_JOINT1_CMD_FRAME_ID
#define ID_ENC0 ROBOT_JOINT0_ENC_FRAME_ID
#define ID_ENC1 ROBOT_JOINT1_ENC_FRAME_ID
#define ID_AUX0 ROBOT_JOINT0_AUX_FRAME_ID
#define ID_AUX1 ROBOT_JOINT1_AUX_FRAME_ID

/* The DBC is the source of truth; these checks fail the build if it drifts from this code. */
typedef char check_cmd0_id[(ID_CMD0 == CAN_CODEC_ID(1u, CAN_CODEC_CMD_CMD)) ? 1 : -1];
typedef char check_cmd1_id[(ID_CMD1 == CAN_CODEC_ID(2u, CAN_CODEC_CMD_CMD)) ? 1 : -1];
typedef char check_enc0_id[(ID_ENC0 == CAN_CODEC_ID(1u, CAN_CODEC_CMD_ENC)) ? 1 : -1];
typedef char check_enc1_id[(ID_ENC1 == CAN_CODEC_ID(2u, CAN_CODEC_CMD_ENC)) ? 1 : -1];
typedef char check_aux0_id[(ID_AUX0 == CAN_CODEC_ID(1u, CAN_CODEC_CMD_AUX)) ? 1 : -1];
typedef char check_aux1_id[(ID_AUX1 == CAN_CODEC_ID(2u, CAN_CODEC_CMD_AUX)) ? 1 : -1];
typedef char check_len[(ROBOT_JOINT0_CMD_LENGTH == CAN_CODEC_DLC && ROBOT_JOINT0_ENC_LENGTH == CAN_CODEC_DLC &&
                        ROBOT_JOINT0_AUX_LENGTH == CAN_CODEC_DLC) ? 1 : -1];
typedef char check_joints[(WIRE_N_JOINTS == 2) ? 1 : -1];

static const uint32_t state_ids[CAN_CODEC_STATE_FRAMES] = {ID_ENC0, ID_ENC1, ID_AUX0, ID_AUX1};
static const uint32_t cmd_ids[CAN_CODEC_CMD_FRAMES] = {ID_CMD0, ID_CMD1};

#define U_RAW_MAX 8388607
#define U_RAW_MIN (-8388608)

/* Severity of the usable statuses, so a message carries the worst of its frames. */
static uint8_t rank(e2e_status_t st)
{
    return st == e2e_status_ok ? 0u : (st == e2e_status_initial ? 1u : 2u);
}
static e2e_status_t unrank(uint8_t r)
{
    return r == 0u ? e2e_status_ok : (r == 1u ? e2e_status_initial : e2e_status_ok_some_lost);
}

/* Low 16 bits of v as a two's-complement int16, without implementation-defined conversions. */
int16_t can_codec_low16(int32_t v)
{
    uint16_t u = (uint16_t)((uint32_t)v & 0xFFFFu);
    return u >= 0x8000u ? (int16_t)((int32_t)u - 65536) : (int16_t)u;
}

uint64_t can_codec_extend_us16(uint16_t stamp_us, uint64_t ref_ns)
{
    uint64_t ref_us = ref_ns / 1000u;
    uint16_t back = (uint16_t)(((uint32_t)(ref_us & 0xFFFFu) - stamp_us) & 0xFFFFu);
    return ref_us < back ? 0u : (ref_us - back) * 1000u;
}

uint32_t can_codec_extend_u16(uint16_t low, uint32_t ref)
{
    uint32_t d = ((uint32_t)low - ref) & 0xFFFFu;
    return d <= 0x8000u ? ref + d : ref - (0x10000u - d);
}

int32_t can_codec_extend_s16(int16_t raw, int32_t ref)
{
    uint32_t d = ((uint32_t)(uint16_t)can_codec_low16(raw) - (uint32_t)ref) & 0xFFFFu;
    int64_t v = (int64_t)ref + (d <= 0x8000u ? (int64_t)d : (int64_t)d - 65536);
    return v > INT32_MAX ? INT32_MAX : (v < INT32_MIN ? INT32_MIN : (int32_t)v);
}

int can_codec_is_cmd_id(uint32_t id)
{
    return id == ID_CMD0 || id == ID_CMD1;
}

int can_codec_is_state_id(uint32_t id)
{
    return id == ID_ENC0 || id == ID_ENC1 || id == ID_AUX0 || id == ID_AUX1;
}

static void err_zero(can_codec_err_t *err)
{
    err->saturated = err->bad_field = err->incomplete = 0u;
    err->complete = err->rejected = 0u;
}

/* Senders of n frames with these ids; -1 if the profile is unknown (then Profile 1). */
static int tx_init(e2e_tx_t *e2e, const uint32_t *ids, unsigned n, e2e_profile_t profile)
{
    unsigned k;
    int rc = 0;
    for (k = 0u; k < n; k++) {
        rc |= e2e_tx_init_profile(&e2e[k], profile, (uint16_t)ids[k]);
    }
    return rc != 0 ? -1 : 0;
}

int can_codec_cmd_tx_init_profile(can_codec_cmd_tx_t *self, e2e_profile_t profile)
{
    err_zero(&self->err);
    return tx_init(self->e2e, cmd_ids, (unsigned)CAN_CODEC_CMD_FRAMES, profile);
}

int can_codec_state_tx_init_profile(can_codec_state_tx_t *self, e2e_profile_t profile)
{
    err_zero(&self->err);
    return tx_init(self->e2e, state_ids, (unsigned)CAN_CODEC_STATE_FRAMES, profile);
}

void can_codec_cmd_tx_init(can_codec_cmd_tx_t *self)
{
    (void)can_codec_cmd_tx_init_profile(self, CAN_CODEC_E2E_DEFAULT);
}

void can_codec_state_tx_init(can_codec_state_tx_t *self)
{
    (void)can_codec_state_tx_init_profile(self, CAN_CODEC_E2E_DEFAULT);
}

int can_codec_cmd_rx_init(can_codec_cmd_rx_t *self, uint8_t max_delta_counter)
{
    return can_codec_cmd_rx_init_profile(self, CAN_CODEC_E2E_DEFAULT, max_delta_counter);
}

int can_codec_state_rx_init(can_codec_state_rx_t *self, uint8_t max_delta_counter)
{
    return can_codec_state_rx_init_profile(self, CAN_CODEC_E2E_DEFAULT, max_delta_counter);
}

int can_codec_cmd_rx_init_profile(can_codec_cmd_rx_t *self, e2e_profile_t profile,
                                  uint8_t max_delta_counter)
{
    unsigned k;
    int rc = 0;
    for (k = 0u; k < (unsigned)CAN_CODEC_CMD_FRAMES; k++) {
        rc |= e2e_rx_init_profile(&self->e2e[k], profile, (uint16_t)cmd_ids[k], max_delta_counter);
    }
    err_zero(&self->err);
    self->have = 0u;
    self->seq16 = 0u;
    self->worst = 0u;
    self->have_last = 0u;
    self->last_seq = 0u;
    for (k = 0u; k < (unsigned)WIRE_N_JOINTS; k++) {
        self->mode[k] = self->flags[k] = self->t_part[k] = 0u;
        self->u_raw[k] = 0;
    }
    return rc != 0 ? -1 : 0;
}

int can_codec_state_rx_init_profile(can_codec_state_rx_t *self, e2e_profile_t profile,
                                    uint8_t max_delta_counter)
{
    unsigned k;
    int rc = 0;
    for (k = 0u; k < (unsigned)CAN_CODEC_STATE_FRAMES; k++) {
        rc |= e2e_rx_init_profile(&self->e2e[k], profile, (uint16_t)state_ids[k], max_delta_counter);
    }
    err_zero(&self->err);
    self->have = 0u;
    self->key16_valid = 0u;
    self->key16 = 0u;
    self->key4 = 0u;
    self->worst = 0u;
    self->have_last = 0u;
    self->have_seq_ref = 0u;
    self->last_cmd_seq = 0u;
    self->n_states = 0u;
    for (k = 0u; k < (unsigned)WIRE_N_JOINTS; k++) {
        self->status_part[k] = 0u;
        self->gray[k] = 0u;
        self->incr[k] = self->wheel[k] = self->force[k] = 0;
        self->t_part[k] = 0u;
        self->last_incr[k] = self->last_wheel[k] = 0;
    }
    return rc != 0 ? -1 : 0;
}

float can_codec_raw_to_u(int32_t raw)
{
    return (float)((double)raw / 1000.0); /* the DBC's 0.001 (test_can_codec checks it) */
}

int32_t can_codec_u_to_raw(can_codec_err_t *err, float u)
{
    float scale = robot_joint0_cmd_u_decode(1); /* one LSB, from the DBC */
    float q;
    int32_t raw;
    if (isnan(u)) {
        err->saturated++;
        return 0;
    }
    if (u > WIRE_U_MAX || u < -WIRE_U_MAX) {
        err->saturated++;
        u = u > 0.0f ? WIRE_U_MAX : -WIRE_U_MAX;
    }
    q = u / scale;
    q = q >= 0.0f ? q + 0.5f : q - 0.5f;
    raw = (q >= (float)U_RAW_MAX) ? U_RAW_MAX : ((q <= (float)U_RAW_MIN) ? U_RAW_MIN : (int32_t)q);
    return raw;
}

void can_codec_cmd_encode(can_codec_cmd_tx_t *self, const wire_cmd_t *cmd,
                          can_codec_frame_t out[CAN_CODEC_CMD_FRAMES])
{
    uint16_t t16 = (uint16_t)((cmd->t_send_ns / 1000u) & 0xFFFFu);
    uint8_t flags = (uint8_t)(cmd->flags & WIRE_CMD_FLAGS_MASK);
    unsigned j;
    if (flags != cmd->flags) {
        self->err.bad_field++;
    }
    for (j = 0u; j < (unsigned)WIRE_N_JOINTS; j++) {
        /* The two generated structs have the same layout; fill joint 0's and pick the packer. */
        struct robot_joint0_cmd_t m;
        uint8_t mode = cmd->mode[j];
        if (mode >= WIRE_MODE_COUNT) {
            self->err.bad_field++;
            mode = (uint8_t)wire_mode_off;
        }
        m.crc = 0u;
        m.counter = 0u;
        m.mode = mode;
        m.flags = flags;
        m.seq = (uint16_t)(cmd->seq & 0xFFFFu);
        m.u = can_codec_u_to_raw(&self->err, cmd->u[j]);
        m.t_send_us_part = (uint8_t)(j == 0u ? (t16 & 0xFFu) : (t16 >> 8));
        out[j].id = cmd_ids[j];
        out[j].dlc = CAN_CODEC_DLC;
        if (j == 0u) {
            (void)robot_joint0_cmd_pack(out[j].data, &m, sizeof out[j].data);
        } else {
            struct robot_joint1_cmd_t m1;
            m1.crc = m.crc; m1.counter = m.counter; m1.mode = m.mode; m1.flags = m.flags;
            m1.seq = m.seq; m1.u = m.u; m1.t_send_us_part = m.t_send_us_part;
            (void)robot_joint1_cmd_pack(out[j].data, &m1, sizeof out[j].data);
        }
        (void)e2e_protect(&self->e2e[j], out[j].data, CAN_CODEC_DLC);
    }
}

void can_codec_state_encode(can_codec_state_tx_t *self, const wire_state_t *state,
                            can_codec_frame_t out[CAN_CODEC_STATE_FRAMES])
{
    uint16_t seq16 = (uint16_t)(state->cmd_seq & 0xFFFFu);
    uint64_t delay_us = state->t_send_ns >= state->t_cmd_rx_ns
                            ? (state->t_send_ns - state->t_cmd_rx_ns) / 1000u : 0u;
    unsigned j, k;
    if ((state->status & 0xFF00u) != 0u) {
        self->err.bad_field++;
    }
    if (state->t_send_ns < state->t_cmd_rx_ns || delay_us > 0xFFFFu) {
        self->err.saturated++;
        delay_us = delay_us > 0xFFFFu ? 0xFFFFu : delay_us;
    }
    for (j = 0u; j < (unsigned)WIRE_N_JOINTS; j++) {
        struct robot_joint0_enc_t e;
        struct robot_joint0_aux_t a;
        e.crc = 0u;
        e.counter = 0u;
        e.status_part = (uint8_t)((state->status >> (4u * j)) & 0x0Fu);
        e.cmd_seq = seq16;
        e.enc_gray = state->enc_gray[j];
        e.enc_incr = can_codec_low16(state->enc_incr_counts[j]);
        a.crc = 0u;
        a.counter = 0u;
        a.cmd_seq_lo = (uint8_t)(seq16 & 0x0Fu);
        a.wheel = can_codec_low16(state->wheel_counts[j]);
        a.force = state->force_raw[j];
        a.t_us_part = j == 0u ? (uint16_t)((state->t_send_ns / 1000u) & 0xFFFFu) : (uint16_t)delay_us;
        out[j].id = state_ids[j];
        out[j + 2u].id = state_ids[j + 2u];
        if (j == 0u) {
            (void)robot_joint0_enc_pack(out[j].data, &e, sizeof out[j].data);
            (void)robot_joint0_aux_pack(out[j + 2u].data, &a, sizeof out[j + 2u].data);
        } else {
            struct robot_joint1_enc_t e1;
            struct robot_joint1_aux_t a1;
            e1.crc = 0u; e1.counter = 0u; e1.status_part = e.status_part; e1.cmd_seq = e.cmd_seq;
            e1.enc_gray = e.enc_gray; e1.enc_incr = e.enc_incr;
            a1.crc = 0u; a1.counter = 0u; a1.cmd_seq_lo = a.cmd_seq_lo; a1.wheel = a.wheel;
            a1.force = a.force; a1.t_us_part = a.t_us_part;
            (void)robot_joint1_enc_pack(out[j].data, &e1, sizeof out[j].data);
            (void)robot_joint1_aux_pack(out[j + 2u].data, &a1, sizeof out[j + 2u].data);
        }
    }
    for (k = 0u; k < (unsigned)CAN_CODEC_STATE_FRAMES; k++) {
        out[k].dlc = CAN_CODEC_DLC;
        (void)e2e_protect(&self->e2e[k], out[k].data, CAN_CODEC_DLC);
    }
}

void can_codec_state_rx_set_cmd_seq_ref(can_codec_state_rx_t *self, uint32_t cmd_seq_ref)
{
    self->last_cmd_seq = cmd_seq_ref;
    self->have_seq_ref = 1u;
}

can_codec_result_t can_codec_cmd_put(can_codec_cmd_rx_t *self, const can_codec_frame_t *frame,
                                     uint64_t rx_ns, wire_cmd_t *out, e2e_status_t *status)
{
    unsigned j;
    e2e_status_t st;
    struct robot_joint0_cmd_t m;
    if (frame->id == ID_CMD0) {
        j = 0u;
    } else if (frame->id == ID_CMD1) {
        j = 1u;
    } else {
        return can_codec_not_ours;
    }
    st = e2e_check(&self->e2e[j], frame->data, frame->dlc);
    if (status != NULL) {
        *status = st;
    }
    if (frame->dlc != CAN_CODEC_DLC || !e2e_status_usable(st)) {
        self->err.rejected++;
        return can_codec_rejected;
    }
    /* Both joints' frames share one layout (checked by the DBC-derived length/ids above). */
    (void)robot_joint0_cmd_unpack(&m, frame->data, CAN_CODEC_DLC);
    if (self->have != 0u && m.seq != self->seq16) {
        self->err.incomplete++;
        self->have = 0u;
    }
    if (self->have == 0u) {
        self->seq16 = m.seq;
        self->worst = 0u;
    }
    self->have = (uint8_t)(self->have | (1u << j));
    self->mode[j] = m.mode;
    self->flags[j] = m.flags;
    self->u_raw[j] = m.u;
    self->t_part[j] = m.t_send_us_part;
    if (rank(st) > self->worst) {
        self->worst = rank(st);
    }
    if (self->have != 0x03u) {
        return can_codec_incomplete;
    }
    out->seq = self->have_last != 0u ? can_codec_extend_u16(self->seq16, self->last_seq) : self->seq16;
    out->t_send_ns = can_codec_extend_us16(
        (uint16_t)((unsigned)self->t_part[0] | ((unsigned)self->t_part[1] << 8)), rx_ns);
    out->n_joints = (uint8_t)WIRE_N_JOINTS;
    for (j = 0u; j < (unsigned)WIRE_MAX_JOINTS; j++) {
        out->mode[j] = j < (unsigned)WIRE_N_JOINTS ? self->mode[j] : 0u;
        out->u[j] = j < (unsigned)WIRE_N_JOINTS ? can_codec_raw_to_u(self->u_raw[j]) : 0.0f;
    }
    out->flags = (uint8_t)(self->flags[0] | self->flags[1]);
    self->last_seq = out->seq;
    self->have_last = 1u;
    self->have = 0u;
    self->err.complete++;
    if (status != NULL) {
        *status = unrank(self->worst);
    }
    return can_codec_complete;
}

can_codec_result_t can_codec_state_put(can_codec_state_rx_t *self, const can_codec_frame_t *frame,
                                       uint64_t rx_ns, wire_state_t *out, e2e_status_t *status)
{
    unsigned k, j;
    e2e_status_t st;
    uint8_t key4;
    for (k = 0u; k < (unsigned)CAN_CODEC_STATE_FRAMES; k++) {
        if (frame->id == state_ids[k]) {
            break;
        }
    }
    if (k == (unsigned)CAN_CODEC_STATE_FRAMES) {
        return can_codec_not_ours;
    }
    st = e2e_check(&self->e2e[k], frame->data, frame->dlc);
    if (status != NULL) {
        *status = st;
    }
    if (frame->dlc != CAN_CODEC_DLC || !e2e_status_usable(st)) {
        self->err.rejected++;
        return can_codec_rejected;
    }
    j = k & 1u;
    if (k < 2u) {
        struct robot_joint0_enc_t e;
        (void)robot_joint0_enc_unpack(&e, frame->data, CAN_CODEC_DLC);
        key4 = (uint8_t)(e.cmd_seq & 0x0Fu);
        if (self->have != 0u &&
            (self->key16_valid != 0u ? e.cmd_seq != self->key16 : key4 != self->key4)) {
            self->err.incomplete++;
            self->have = 0u;
        }
        if (self->have == 0u) {
            self->worst = 0u;
        }
        self->key16 = e.cmd_seq;
        self->key16_valid = 1u;
        self->key4 = key4;
        self->status_part[j] = e.status_part;
        self->gray[j] = e.enc_gray;
        self->incr[j] = e.enc_incr;
    } else {
        struct robot_joint0_aux_t a;
        (void)robot_joint0_aux_unpack(&a, frame->data, CAN_CODEC_DLC);
        if (self->have != 0u && a.cmd_seq_lo != self->key4) {
            self->err.incomplete++;
            self->have = 0u;
        }
        if (self->have == 0u) {
            self->worst = 0u;
            self->key16_valid = 0u;
        }
        self->key4 = a.cmd_seq_lo;
        self->wheel[j] = a.wheel;
        self->force[j] = a.force;
        self->t_part[j] = a.t_us_part;
    }
    self->have = (uint8_t)(self->have | (1u << k));
    if (rank(st) > self->worst) {
        self->worst = rank(st);
    }
    if (self->have != 0x0Fu) {
        return can_codec_incomplete;
    }
    out->seq = self->n_states++;
    out->cmd_seq = self->have_seq_ref != 0u ? can_codec_extend_u16(self->key16, self->last_cmd_seq)
                                         : self->key16;
    out->t_send_ns = can_codec_extend_us16(self->t_part[0], rx_ns);
    out->t_cmd_rx_ns = out->t_send_ns >= (uint64_t)self->t_part[1] * 1000u
                           ? out->t_send_ns - (uint64_t)self->t_part[1] * 1000u : 0u;
    out->status = (uint16_t)((unsigned)self->status_part[0] | ((unsigned)self->status_part[1] << 4));
    out->n_joints = (uint8_t)WIRE_N_JOINTS;
    for (j = (unsigned)WIRE_N_JOINTS; j < (unsigned)WIRE_MAX_JOINTS; j++) {
        out->enc_gray[j] = 0u;
        out->enc_incr_counts[j] = 0;
    }
    for (j = 0u; j < (unsigned)WIRE_N_JOINTS; j++) {
        out->enc_gray[j] = self->gray[j];
        out->force_raw[j] = self->force[j];
        if (self->have_last != 0u) {
            out->enc_incr_counts[j] = can_codec_extend_s16(self->incr[j], self->last_incr[j]);
            out->wheel_counts[j] = can_codec_extend_s16(self->wheel[j], self->last_wheel[j]);
        } else {
            out->enc_incr_counts[j] = self->incr[j];
            out->wheel_counts[j] = self->wheel[j];
        }
        self->last_incr[j] = out->enc_incr_counts[j];
        self->last_wheel[j] = out->wheel_counts[j];
    }
    self->last_cmd_seq = out->cmd_seq;
    self->have_seq_ref = 1u;
    self->have_last = 1u;
    self->have = 0u;
    self->key16_valid = 0u;
    self->err.complete++;
    if (status != NULL) {
        *status = unrank(self->worst);
    }
    return can_codec_complete;
}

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

typedef char check_fd_auth_ids[(ROBOT_FD_CMD_A1_FRAME_ID == 0xE1u && ROBOT_FD_CMD_A4_FRAME_ID == 0xE4u &&
                                ROBOT_FD_STATE_A1_FRAME_ID == 0xF1u &&
                                ROBOT_FD_STATE_A4_FRAME_ID == 0xF4u &&
                                ROBOT_FD_STATE_A4_LENGTH <= CAN_FD_MAX_LEN) ? 1 : -1];

typedef char check_fd_image_ids[(ROBOT_FD_STATE_V1_FRAME_ID == (ROBOT_FD_STATE_N1_FRAME_ID | 0x08u) &&
                                 ROBOT_FD_STATE_V4_FRAME_ID == (ROBOT_FD_STATE_N4_FRAME_ID | 0x08u) &&
                                 ROBOT_FD_STATE_AV1_FRAME_ID == (ROBOT_FD_STATE_A1_FRAME_ID | 0x08u) &&
                                 ROBOT_FD_STATE_AV4_FRAME_ID == (ROBOT_FD_STATE_A4_FRAME_ID | 0x08u) &&
                                 ROBOT_FD_STATE_AV4_LENGTH <= CAN_FD_MAX_LEN &&
                                 WIRE_MAX_POINTS == 4) ? 1 : -1];

/* Per kind (0 commands, 1 states, 2 states with the camera's image) and joint count
 * 0..WIRE_MAX_JOINTS: ids and lengths (0: not carried), unauthenticated [0] and authenticated [1]. */
static const uint32_t ids[2][3][WIRE_MAX_JOINTS + 1] = {
    {{0u, ROBOT_FD_CMD_N1_FRAME_ID, 0u, ROBOT_FD_CMD_N3_FRAME_ID, ROBOT_FD_CMD_N4_FRAME_ID},
     {0u, ROBOT_FD_STATE_N1_FRAME_ID, 0u, ROBOT_FD_STATE_N3_FRAME_ID, ROBOT_FD_STATE_N4_FRAME_ID},
     {0u, ROBOT_FD_STATE_V1_FRAME_ID, 0u, ROBOT_FD_STATE_V3_FRAME_ID, ROBOT_FD_STATE_V4_FRAME_ID}},
    {{0u, ROBOT_FD_CMD_A1_FRAME_ID, ROBOT_FD_CMD_A2_FRAME_ID, ROBOT_FD_CMD_A3_FRAME_ID,
      ROBOT_FD_CMD_A4_FRAME_ID},
     {0u, ROBOT_FD_STATE_A1_FRAME_ID, ROBOT_FD_STATE_A2_FRAME_ID, ROBOT_FD_STATE_A3_FRAME_ID,
      ROBOT_FD_STATE_A4_FRAME_ID},
     {0u, ROBOT_FD_STATE_AV1_FRAME_ID, 0u, ROBOT_FD_STATE_AV3_FRAME_ID, ROBOT_FD_STATE_AV4_FRAME_ID}}};
static const uint8_t lens[2][3][WIRE_MAX_JOINTS + 1] = {
    {{0u, ROBOT_FD_CMD_N1_LENGTH, 0u, ROBOT_FD_CMD_N3_LENGTH, ROBOT_FD_CMD_N4_LENGTH},
     {0u, ROBOT_FD_STATE_N1_LENGTH, 0u, ROBOT_FD_STATE_N3_LENGTH, ROBOT_FD_STATE_N4_LENGTH},
     {0u, ROBOT_FD_STATE_V1_LENGTH, 0u, ROBOT_FD_STATE_V3_LENGTH, ROBOT_FD_STATE_V4_LENGTH}},
    {{0u, ROBOT_FD_CMD_A1_LENGTH, ROBOT_FD_CMD_A2_LENGTH, ROBOT_FD_CMD_A3_LENGTH,
      ROBOT_FD_CMD_A4_LENGTH},
     {0u, ROBOT_FD_STATE_A1_LENGTH, ROBOT_FD_STATE_A2_LENGTH, ROBOT_FD_STATE_A3_LENGTH,
      ROBOT_FD_STATE_A4_LENGTH},
     {0u, ROBOT_FD_STATE_AV1_LENGTH, 0u, ROBOT_FD_STATE_AV3_LENGTH, ROBOT_FD_STATE_AV4_LENGTH}}};

enum { kind_cmd = 0, kind_state = 1, kind_image = 2 };

/* The MAC fits after the signals of every authenticated frame (fd_dbc.py: the smallest CAN FD
 * length of signals + CAN_FD_TAG_LEN). */
typedef char check_fd_auth_room[(ROBOT_FD_CMD_A1_LENGTH >= 12u + CAN_FD_TAG_LEN &&
                                 ROBOT_FD_CMD_A2_LENGTH >= 16u + CAN_FD_TAG_LEN &&
                                 ROBOT_FD_CMD_A3_LENGTH >= 20u + CAN_FD_TAG_LEN &&
                                 ROBOT_FD_CMD_A4_LENGTH >= 24u + CAN_FD_TAG_LEN &&
                                 ROBOT_FD_STATE_A1_LENGTH >= 21u + CAN_FD_TAG_LEN &&
                                 ROBOT_FD_STATE_A2_LENGTH >= 25u + CAN_FD_TAG_LEN &&
                                 ROBOT_FD_STATE_A3_LENGTH >= 29u + CAN_FD_TAG_LEN &&
                                 ROBOT_FD_STATE_A4_LENGTH >= 33u + CAN_FD_TAG_LEN) ? 1 : -1];

static uint32_t id_of(int auth, int kind, unsigned n)
{
    return n <= (unsigned)WIRE_MAX_JOINTS ? ids[auth != 0][kind][n] : 0u;
}

static unsigned len_of(int auth, int kind, unsigned n)
{
    return id_of(auth, kind, n) != 0u ? lens[auth != 0][kind][n] : 0u;
}

int can_fd_carries(unsigned n_joints)
{
    return id_of(0, kind_cmd, n_joints) != 0u;
}

uint32_t can_fd_cmd_id(unsigned n_joints) { return id_of(0, kind_cmd, n_joints); }
uint32_t can_fd_state_id(unsigned n_joints) { return id_of(0, kind_state, n_joints); }
unsigned can_fd_cmd_len(unsigned n_joints) { return len_of(0, kind_cmd, n_joints); }
unsigned can_fd_state_len(unsigned n_joints) { return len_of(0, kind_state, n_joints); }
uint32_t can_fd_auth_cmd_id(unsigned n_joints) { return id_of(1, kind_cmd, n_joints); }
uint32_t can_fd_auth_state_id(unsigned n_joints) { return id_of(1, kind_state, n_joints); }
unsigned can_fd_auth_cmd_len(unsigned n_joints) { return len_of(1, kind_cmd, n_joints); }
unsigned can_fd_auth_state_len(unsigned n_joints) { return len_of(1, kind_state, n_joints); }

static unsigned count_of(int auth, int kind, uint32_t id)
{
    unsigned n;
    for (n = 1u; n <= (unsigned)WIRE_MAX_JOINTS; n++) {
        if (id_of(auth, kind, n) != 0u && id_of(auth, kind, n) == id) {
            return n;
        }
    }
    return 0u;
}

/* The kind of a state id: the camera's (kind_image) or the plain one (kind_state, also for an id
 * that is neither); a state receiver takes both. */
static int kind_of_state(int auth, uint32_t id)
{
    return count_of(auth, kind_image, id) != 0u ? kind_image : kind_state;
}

/* The joint count of a state id, with the camera's image or without. */
static unsigned state_count_of(int auth, uint32_t id)
{
    return count_of(auth, kind_of_state(auth, id), id);
}

unsigned can_fd_cmd_count_of(uint32_t id) { return count_of(0, kind_cmd, id); }
unsigned can_fd_state_count_of(uint32_t id) { return state_count_of(0, id); }
unsigned can_fd_auth_cmd_count_of(uint32_t id) { return count_of(1, kind_cmd, id); }
unsigned can_fd_auth_state_count_of(uint32_t id) { return state_count_of(1, id); }
int can_fd_is_image_state(uint32_t id)
{
    return count_of(0, kind_image, id) != 0u || count_of(1, kind_image, id) != 0u;
}
uint32_t can_fd_image_state_id(unsigned n_joints, int auth) { return id_of(auth, kind_image, n_joints); }
unsigned can_fd_image_state_len(unsigned n_joints, int auth) { return len_of(auth, kind_image, n_joints); }

static void err_zero(can_codec_err_t *err)
{
    memset(err, 0, sizeof *err);
}

static int tx_init(can_fd_tx_t *self, unsigned n, int kind, e2e_profile_t profile,
                   const can_fd_mac_t *mac)
{
    const uint32_t id = id_of(mac != NULL, kind, n);
    err_zero(&self->err);
    self->n_joints = (uint8_t)n;
    self->mac = mac;
    return (e2e_tx_init_profile(&self->e2e, profile, (uint16_t)id) != 0 || id == 0u ||
            (mac != NULL && mac->mac64 == NULL)) ? -1 : 0;
}

static int rx_init(can_fd_rx_t *self, unsigned n, int kind, e2e_profile_t profile, uint8_t max_delta,
                   const can_fd_mac_t *mac)
{
    const uint32_t id = id_of(mac != NULL, kind, n);
    memset(self, 0, sizeof *self);
    self->n_joints = (uint8_t)n;
    self->state = (uint8_t)kind;
    self->mac = mac;
    return (e2e_rx_init_profile(&self->e2e, profile, (uint16_t)id, max_delta) != 0 || id == 0u ||
            (mac != NULL && mac->mac64 == NULL)) ? -1 : 0;
}

int can_fd_cmd_tx_init(can_fd_tx_t *self, unsigned n_joints, e2e_profile_t profile)
{
    return tx_init(self, n_joints, kind_cmd, profile, NULL);
}

int can_fd_state_tx_init(can_fd_tx_t *self, unsigned n_joints, e2e_profile_t profile)
{
    return tx_init(self, n_joints, kind_state, profile, NULL);
}

int can_fd_cmd_rx_init(can_fd_rx_t *self, unsigned n_joints, e2e_profile_t profile,
                       uint8_t max_delta_counter)
{
    return rx_init(self, n_joints, kind_cmd, profile, max_delta_counter, NULL);
}

int can_fd_state_rx_init(can_fd_rx_t *self, unsigned n_joints, e2e_profile_t profile,
                         uint8_t max_delta_counter)
{
    return rx_init(self, n_joints, kind_state, profile, max_delta_counter, NULL);
}

int can_fd_cmd_tx_init_auth(can_fd_tx_t *self, unsigned n_joints, e2e_profile_t profile,
                            const can_fd_mac_t *mac)
{
    return tx_init(self, n_joints, kind_cmd, profile, mac);
}

int can_fd_state_tx_init_auth(can_fd_tx_t *self, unsigned n_joints, e2e_profile_t profile,
                              const can_fd_mac_t *mac)
{
    return tx_init(self, n_joints, kind_state, profile, mac);
}

int can_fd_cmd_rx_init_auth(can_fd_rx_t *self, unsigned n_joints, e2e_profile_t profile,
                            uint8_t max_delta_counter, const can_fd_mac_t *mac)
{
    return rx_init(self, n_joints, kind_cmd, profile, max_delta_counter, mac);
}

int can_fd_state_rx_init_auth(can_fd_rx_t *self, unsigned n_joints, e2e_profile_t profile,
                              uint8_t max_delta_counter, const can_fd_mac_t *mac)
{
    return rx_init(self, n_joints, kind_state, profile, max_delta_counter, mac);
}

/* E2E over a frame longer than a classic one, as e2e_p01/p02_protect and _check do over 8 bytes:
 * the CRC of the profile over (data id, bytes 1..len-1) (Profile 1: id low, id high first;
 * Profile 2: DataIDList[counter], the id's low byte, last), the counter in byte 1 bits 0-3.
 * len: the bytes covered (an authenticated frame's length less its MAC). */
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

/* The bytes the CRC covers in a frame of this id and length (the MAC excluded). */
static unsigned crc_span(uint32_t id, unsigned len)
{
    const int auth = count_of(1, kind_cmd, id) != 0u || state_count_of(1, id) != 0u;
    return auth ? len - CAN_FD_TAG_LEN : len;
}

static void protect(e2e_tx_t *e2e, can_fd_frame_t *f)
{
    const uint8_t counter = e2e_tx_next_counter(e2e);
    f->data[1] = (uint8_t)((f->data[1] & 0xF0u) | (counter & 0x0Fu));
    /* the data id is the frame's id (e2e->data_id is the plain state's; the camera variant has its own) */
    f->data[0] = fd_crc((e2e_profile_t)e2e->profile, (uint16_t)f->id, f->data, crc_span(f->id, f->len));
}

static int crc_ok(e2e_profile_t profile, uint32_t id, const can_fd_frame_t *f, unsigned len)
{
    return f->len == len && len >= 2u &&
           fd_crc(profile, (uint16_t)id, f->data, crc_span(id, len)) == f->data[0];
}

int can_fd_frame_crc_ok(e2e_profile_t profile, const can_fd_frame_t *f)
{
    int auth, kind;
    for (auth = 0; auth < 2; auth++) {
        for (kind = kind_cmd; kind <= kind_image; kind++) {
            const unsigned n = count_of(auth, kind, f->id);
            if (n != 0u) {
                return crc_ok(profile, f->id, f, len_of(auth, kind, n));
            }
        }
    }
    return 0;
}

/* The freshness value of an authenticated frame (can_fd_codec.h): a command's seq (bytes 2..5),
 * a state's cmd_seq (low 16 bits in bytes 3..4) extended against ref when have_ref. */
static uint32_t freshness(int kind, const can_fd_frame_t *f, uint32_t ref, int have_ref)
{
    if (kind == kind_cmd) {
        return (uint32_t)f->data[2] | ((uint32_t)f->data[3] << 8) | ((uint32_t)f->data[4] << 16) |
               ((uint32_t)f->data[5] << 24);
    }
    {
        const uint16_t low = (uint16_t)((unsigned)f->data[3] | ((unsigned)f->data[4] << 8));
        return have_ref ? can_codec_extend_u16(low, ref) : low;
    }
}

/* The full MAC of f (its length set, the MAC bytes excluded) with freshness value fv. */
static void mac_of(const can_fd_mac_t *mac, const can_fd_frame_t *f, uint32_t fv,
                   uint8_t out[CAN_FD_MAC_LEN])
{
    uint8_t buf[3u + CAN_FD_MAX_LEN + 4u];
    const unsigned n = f->len - CAN_FD_TAG_LEN;
    buf[0] = (uint8_t)(f->id & 0xFFu);
    buf[1] = (uint8_t)((f->id >> 8) & 0x07u);
    buf[2] = f->len;
    memcpy(&buf[3], f->data, n);
    buf[3u + n] = (uint8_t)(fv & 0xFFu);
    buf[4u + n] = (uint8_t)((fv >> 8) & 0xFFu);
    buf[5u + n] = (uint8_t)((fv >> 16) & 0xFFu);
    buf[6u + n] = (uint8_t)(fv >> 24);
    mac->mac64(mac->key, buf, (size_t)n + 7u, out);
}

/* 1 when f's last CAN_FD_TAG_LEN bytes are the truncated MAC for fv; the comparison takes the same
 * time whatever the bytes (no early exit). */
static int mac_matches(const can_fd_mac_t *mac, const can_fd_frame_t *f, uint32_t fv)
{
    uint8_t full[CAN_FD_MAC_LEN];
    unsigned k, diff = 0u;
    mac_of(mac, f, fv, full);
    for (k = 0u; k < CAN_FD_TAG_LEN; k++) {
        diff |= (unsigned)(full[k] ^ f->data[f->len - CAN_FD_TAG_LEN + k]);
    }
    return diff == 0u;
}

int can_fd_tag_ok(const can_fd_mac_t *mac, const can_fd_frame_t *f, uint32_t seq_ref)
{
    int kind;
    for (kind = kind_cmd; kind <= kind_image; kind++) {
        const unsigned n = count_of(1, kind, f->id);
        if (n != 0u) {
            return mac != NULL && f->len == len_of(1, kind, n) &&
                   mac_matches(mac, f, freshness(kind, f, seq_ref, 1));
        }
    }
    return 0;
}

/* The sender's last step: E2E, then the MAC over it (fv the message's freshness value). */
static void seal(can_fd_tx_t *self, can_fd_frame_t *f, uint32_t fv)
{
    protect(&self->e2e, f);
    if (self->mac != NULL) {
        uint8_t full[CAN_FD_MAC_LEN];
        mac_of(self->mac, f, fv, full);
        memcpy(&f->data[f->len - CAN_FD_TAG_LEN], full, CAN_FD_TAG_LEN);
    }
}

/* Bytes of the signals of n joints (the 4-joint layout's first bytes; fd_dbc.py CMD_HEAD,
 * STATE_HEAD, JOINT_BYTES): the rest of a frame is zero, the MAC excepted. */
static unsigned payload_len(int kind, unsigned n)
{
    return (kind == kind_cmd ? 8u : (kind == kind_state ? 17u : 39u)) + 4u * n;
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
    out->id = id_of(self->mac != NULL, kind_cmd, self->n_joints);
    out->len = (uint8_t)len_of(self->mac != NULL, kind_cmd, self->n_joints);
    memset(&out->data[payload_len(kind_cmd, self->n_joints)], 0,
           CAN_FD_MAX_LEN - payload_len(kind_cmd, self->n_joints));
    seal(self, out, cmd->seq);
}

/* The header and joint fields STATE_N4 and STATE_V4 share (the same names in both generated
 * structs): one copy for both directions. */
#define STATE_FIELDS_COPY(dst, src)                                                              \
    do {                                                                                         \
        (dst)->crc = (src)->crc; (dst)->counter = (src)->counter; (dst)->status = (src)->status; \
        (dst)->cmd_seq = (src)->cmd_seq; (dst)->t_send_us = (src)->t_send_us;                    \
        (dst)->plant_delay_us = (src)->plant_delay_us; (dst)->wheel0 = (src)->wheel0;            \
        (dst)->wheel1 = (src)->wheel1; (dst)->force_x = (src)->force_x;                          \
        (dst)->force_y = (src)->force_y; (dst)->enc_gray_0 = (src)->enc_gray_0;                  \
        (dst)->enc_incr_0 = (src)->enc_incr_0; (dst)->enc_gray_1 = (src)->enc_gray_1;            \
        (dst)->enc_incr_1 = (src)->enc_incr_1; (dst)->enc_gray_2 = (src)->enc_gray_2;            \
        (dst)->enc_incr_2 = (src)->enc_incr_2; (dst)->enc_gray_3 = (src)->enc_gray_3;            \
        (dst)->enc_incr_3 = (src)->enc_incr_3;                                                   \
    } while (0)

/* A normalized coordinate in Q1.15 (CAN_FD_XY_LSB), rounded to nearest, ties away from zero: 0,
 * or -1 when x is not in [-1, 1) (NaN included). x * 2^15 is exact in float, so the only error is
 * the rounding's half LSB. */
static int xy_to_raw(float x, int16_t *raw)
{
    float q;
    if (!(x >= -1.0f && x < 1.0f)) {
        return -1;
    }
    q = x * 32768.0f;
    q = q >= 0.0f ? q + 0.5f : q - 0.5f;
    *raw = q >= 32767.0f ? (int16_t)32767 : (int16_t)q;
    return 0;
}

/* The camera's image into STATE_V4's fields. A point the frame cannot carry as it is (a status
 * beyond WIRE_PT_STATUS_MAX: bad_field; a coordinate outside [-1, 1) or not finite: saturated)
 * travels as outside with 0 in its place, never as a number; more than WIRE_MAX_POINTS points
 * (bad_field) travel as the first WIRE_MAX_POINTS. */
static void image_encode(can_codec_err_t *err, const wire_image_t *img, struct robot_fd_state_v4_t *v)
{
    uint8_t *const st[WIRE_MAX_POINTS] = {&v->pt_status_0, &v->pt_status_1, &v->pt_status_2,
                                          &v->pt_status_3};
    int16_t *const x[WIRE_MAX_POINTS] = {&v->x_0, &v->x_1, &v->x_2, &v->x_3};
    int16_t *const y[WIRE_MAX_POINTS] = {&v->y_0, &v->y_1, &v->y_2, &v->y_3};
    unsigned i;
    v->n_points = img->n_points <= (uint8_t)WIRE_MAX_POINTS ? img->n_points : (uint8_t)WIRE_MAX_POINTS;
    err->bad_field += img->n_points <= (uint8_t)WIRE_MAX_POINTS ? 0u : 1u;
    v->frame = img->frame;
    for (i = 0u; i < v->n_points; i++) {
        uint8_t s = img->pt_status[i];
        int16_t rx = 0, ry = 0;
        if (s > WIRE_PT_STATUS_MAX) {
            err->bad_field++;
            s = (uint8_t)WIRE_PT_OUTSIDE;
        } else if (s == WIRE_PT_OK &&
                   (xy_to_raw(img->xy[i][0], &rx) != 0 || xy_to_raw(img->xy[i][1], &ry) != 0)) {
            err->saturated++;
            s = (uint8_t)WIRE_PT_OUTSIDE;
            rx = 0;
            ry = 0;
        }
        *st[i] = s;
        *x[i] = rx;
        *y[i] = ry;
    }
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
    const int kind = state->img.n_points != 0u && id_of(0, kind_image, self->n_joints) != 0u
                         ? kind_image : kind_state;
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
    if (kind == kind_image) {
        struct robot_fd_state_v4_t v;
        memset(&v, 0, sizeof v);
        STATE_FIELDS_COPY(&v, &m);
        image_encode(&self->err, &state->img, &v);
        (void)robot_fd_state_v4_pack(out->data, &v, sizeof out->data);
    } else {
        (void)robot_fd_state_n4_pack(out->data, &m, sizeof out->data);
    }
    out->id = id_of(self->mac != NULL, kind, self->n_joints);
    out->len = (uint8_t)len_of(self->mac != NULL, kind, self->n_joints);
    memset(&out->data[payload_len(kind, self->n_joints)], 0,
           CAN_FD_MAX_LEN - payload_len(kind, self->n_joints));
    seal(self, out, state->cmd_seq);
}

void can_fd_state_rx_set_cmd_seq_ref(can_fd_rx_t *self, uint32_t cmd_seq_ref)
{
    self->last_cmd_seq = cmd_seq_ref;
    self->have_seq_ref = 1u;
}

/* A repeated counter with other bytes than the last usable frame: a second sender. */
static int frame_differs(const can_fd_rx_t *self, const can_fd_frame_t *f)
{
    return self->have_last_frame != 0u &&
           (f->len != self->last_len || memcmp(f->data, self->last_data, f->len) != 0);
}

/* The checks both directions make before unpacking: whose frame, its length, its MAC
 * (authenticated) and E2E. The frame's bytes from the end of its signals on are taken as 0 (its
 * layout is the 4-joint one's first bytes). */
static can_codec_result_t judge(can_fd_rx_t *self, const can_fd_frame_t *frame, uint8_t *buf,
                                e2e_status_t *status, int *kind_out)
{
    const int auth = self->mac != NULL;
    const int kind = self->state != 0u ? kind_of_state(auth, frame->id) : kind_cmd;
    const unsigned other = count_of(auth, kind, frame->id);
    const unsigned len = len_of(auth, kind, self->n_joints);
    e2e_status_t st;
    *kind_out = kind;
    if (other == 0u) {
        if (auth && (self->state != 0u ? state_count_of(0, frame->id)
                                       : count_of(0, kind_cmd, frame->id)) != 0u) {
            self->bad_mac++; /* an unauthenticated frame of its kind: no MAC */
            return can_codec_bad_mac;
        }
        return can_codec_not_ours;
    }
    if (other != self->n_joints) {
        if (!crc_ok((e2e_profile_t)self->e2e.profile, frame->id, frame, len_of(auth, kind, other))) {
            return can_codec_not_ours;
        }
        self->other_count++;
        return can_codec_other_count;
    }
    if (auth && (frame->len != len ||
                 !mac_matches(self->mac, frame, freshness(kind, frame, self->last_cmd_seq,
                                                          self->have_seq_ref != 0u)))) {
        self->bad_mac++;
        return can_codec_bad_mac;
    }
    if (frame->len != len || frame->len < 2u) {
        st = e2e_rx_update(&self->e2e, 0, 0u);
    } else {
        st = e2e_rx_update(&self->e2e, crc_ok((e2e_profile_t)self->e2e.profile, frame->id, frame, len),
                           (uint8_t)(frame->data[1] & 0x0Fu));
    }
    if (status != NULL) {
        *status = st;
    }
    if (st == e2e_status_repeated && frame_differs(self, frame)) {
        self->conflicts = self->conflicts < UINT32_MAX ? self->conflicts + 1u : UINT32_MAX;
    }
    if (!e2e_status_usable(st)) {
        self->err.rejected++;
        return can_codec_rejected;
    }
    memcpy(self->last_data, frame->data, frame->len);
    self->last_len = frame->len;
    self->have_last_frame = 1u;
    memset(buf, 0, CAN_FD_MAX_LEN);
    memcpy(buf, frame->data, payload_len(kind, self->n_joints));
    return can_codec_complete;
}

can_codec_result_t can_fd_cmd_put(can_fd_rx_t *self, const can_fd_frame_t *frame, uint64_t rx_ns,
                                  wire_cmd_t *out, e2e_status_t *status)
{
    struct robot_fd_cmd_n4_t m;
    uint8_t buf[CAN_FD_MAX_LEN];
    int kind;
    const can_codec_result_t r = judge(self, frame, buf, status, &kind);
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
            out->u[j] = can_codec_raw_to_u(u[j]); /* the DBC's 0.001, rounded once */
        }
        self->last_cmd_seq = out->seq; /* the plant's full counter (can_fd_tag_ok's seq_ref) */
        self->have_seq_ref = 1u;
    }
    self->err.complete++;
    return can_codec_complete;
}

/* STATE_V4's image fields into img: 0, or -1 when they are not an image a sender of ours sends
 * (more than WIRE_MAX_POINTS points, a status beyond WIRE_PT_STATUS_MAX, a status or a
 * coordinate other than 0 beyond n_points, a coordinate other than 0 on a point not imaged). */
static int image_decode(const struct robot_fd_state_v4_t *v, wire_image_t *img)
{
    const uint8_t st[WIRE_MAX_POINTS] = {v->pt_status_0, v->pt_status_1, v->pt_status_2, v->pt_status_3};
    const int16_t x[WIRE_MAX_POINTS] = {v->x_0, v->x_1, v->x_2, v->x_3};
    const int16_t y[WIRE_MAX_POINTS] = {v->y_0, v->y_1, v->y_2, v->y_3};
    unsigned i;
    if (v->n_points > (uint8_t)WIRE_MAX_POINTS) {
        return -1;
    }
    for (i = 0u; i < (unsigned)WIRE_MAX_POINTS; i++) {
        const int in = i < (unsigned)v->n_points;
        if ((in && st[i] > WIRE_PT_STATUS_MAX) || (!in && st[i] != 0u) ||
            ((!in || st[i] != WIRE_PT_OK) && (x[i] != 0 || y[i] != 0))) {
            return -1;
        }
        img->pt_status[i] = st[i];
        img->xy[i][0] = (float)x[i] * CAN_FD_XY_LSB; /* exact: a 16-bit integer times 2^-15 */
        img->xy[i][1] = (float)y[i] * CAN_FD_XY_LSB;
    }
    img->n_points = v->n_points;
    img->frame = v->frame;
    return 0;
}

can_codec_result_t can_fd_state_put(can_fd_rx_t *self, const can_fd_frame_t *frame, uint64_t rx_ns,
                                    wire_state_t *out, e2e_status_t *status)
{
    struct robot_fd_state_n4_t m;
    uint8_t buf[CAN_FD_MAX_LEN];
    wire_image_t img;
    int kind;
    const can_codec_result_t r = judge(self, frame, buf, status, &kind);
    if (r != can_codec_complete) {
        return r;
    }
    memset(&img, 0, sizeof img);
    if (kind == kind_image) {
        struct robot_fd_state_v4_t v;
        (void)robot_fd_state_v4_unpack(&v, buf, CAN_FD_MAX_LEN);
        if (image_decode(&v, &img) != 0) {
            self->err.bad_field++;
            self->err.rejected++;
            return can_codec_rejected;
        }
        STATE_FIELDS_COPY(&m, &v);
    } else {
        (void)robot_fd_state_n4_unpack(&m, buf, CAN_FD_MAX_LEN);
    }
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
        out->img = img;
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

uint32_t can_fd_auth_period_ns(unsigned n_joints, int worst)
{
    return can_fd_frame_ns(len_of(1, kind_cmd, n_joints), worst) +
           can_fd_frame_ns(len_of(1, kind_state, n_joints), worst);
}

uint32_t can_fd_image_period_ns(unsigned n_joints, int auth, int worst)
{
    return can_fd_frame_ns(len_of(auth, kind_cmd, n_joints), worst) +
           can_fd_frame_ns(len_of(auth, kind_image, n_joints), worst);
}

uint32_t can_fd_period_ns(unsigned n_joints, int worst)
{
    if (!can_fd_carries(n_joints)) {
        return can_classic_period_ns(n_joints, worst);
    }
    return can_fd_frame_ns(can_fd_cmd_len(n_joints), worst) +
           can_fd_frame_ns(can_fd_state_len(n_joints), worst);
}

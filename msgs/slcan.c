/* msgs/slcan.c - the SLCAN line codec of msgs/slcan.h (bare-metal clean: no heap, stdio, OS or
 * mutable statics). */
#include "msgs/slcan.h"

#define SLCAN_STD_ID_MAX 0x7FFu
#define SLCAN_EXT_ID_MAX 0x1FFFFFFFu

static void inc(uint32_t *c)
{
    if (*c != UINT32_MAX) {
        (*c)++;
    }
}

/* 0..15 for a hex digit (either case), -1 otherwise. */
static int hex_val(char c)
{
    if (c >= '0' && c <= '9') {
        return c - '0';
    }
    if (c >= 'A' && c <= 'F') {
        return c - 'A' + 10;
    }
    if (c >= 'a' && c <= 'f') {
        return c - 'a' + 10;
    }
    return -1;
}

/* n hex digits at s into *v; 0, or -1 on a non-hex digit. */
static int hex_n(const char *s, unsigned n, uint32_t *v)
{
    uint32_t acc = 0u;
    unsigned i;
    for (i = 0u; i < n; i++) {
        const int d = hex_val(s[i]);
        if (d < 0) {
            return -1;
        }
        acc = (acc << 4) | (uint32_t)d;
    }
    *v = acc;
    return 0;
}

static void reset_line(slcan_rx_t *self)
{
    self->len = 0u;
    self->overflow = 0u;
    self->bad = 0u;
}

void slcan_rx_init(slcan_rx_t *self)
{
    unsigned i;
    for (i = 0u; i <= SLCAN_LINE_MAX; i++) {
        self->line[i] = '\0';
    }
    reset_line(self);
    self->fd_brs = 0u;
    self->fd.id = 0u;
    self->fd.len = 0u;
    for (i = 0u; i < CAN_FD_MAX_LEN; i++) {
        self->fd.data[i] = 0u;
    }
    self->err.lines = 0u;
    self->err.frames = 0u;
    self->err.too_long = 0u;
    self->err.bad_char = 0u;
    self->err.bad_hex = 0u;
    self->err.bad_len = 0u;
    self->err.unknown = 0u;
    self->err.ext_or_rtr = 0u;
    self->err.cmds = 0u;
    self->err.acks = 0u;
    self->err.naks = 0u;
    self->err.fd_frames = 0u;
}

/* Data bytes of a CAN FD DLC 0..15 (ISO 11898-1: 0..8, then 12, 16, 20, 24, 32, 48, 64). */
static const uint8_t fd_dlc_len[16] = {0u, 1u, 2u, 3u, 4u, 5u, 6u, 7u, 8u, 12u, 16u, 20u, 24u, 32u, 48u, 64u};

/* The DLC of a CAN FD length, or -1 when len is none. */
static int fd_dlc_of(unsigned len)
{
    int d;
    for (d = 0; d < 16; d++) {
        if (fd_dlc_len[d] == len) {
            return d;
        }
    }
    return -1;
}

/* 1 for the first character of a frame line: classic t T r R, CAN FD d D b B. */
static int is_frame_kind(char c)
{
    return c == 't' || c == 'T' || c == 'r' || c == 'R' || c == 'd' || c == 'D' || c == 'b' ||
           c == 'B';
}

/* A frame line of len characters (slcan.h: its checks in the order they apply), decoded into
 * *out with its data length in out->len (zeros after it). The counter to raise on a defect or on
 * an extended/remote frame, or NULL for a delivered standard data frame. */
static uint32_t *decode_frame(slcan_rx_t *self, const char *s, unsigned len, can_fd_frame_t *out)
{
    const int ext = s[0] == 'T' || s[0] == 'R' || s[0] == 'D' || s[0] == 'B';
    const int rtr = s[0] == 'r' || s[0] == 'R';
    const int fd = s[0] == 'd' || s[0] == 'D' || s[0] == 'b' || s[0] == 'B';
    const unsigned id_digits = ext ? 8u : 3u;
    const unsigned head = 1u + id_digits + 1u; /* kind, id, dlc */
    uint32_t id = 0u, dlc = 0u;
    unsigned i, n_data;
    if (len < head) {
        return &self->err.bad_len;
    }
    if (hex_n(s + 1, id_digits, &id) != 0 || hex_n(s + 1 + id_digits, 1u, &dlc) != 0) {
        return &self->err.bad_hex;
    }
    n_data = rtr ? 0u : (fd ? fd_dlc_len[dlc] : (unsigned)dlc);
    if ((!fd && dlc > 8u) || id > (ext ? SLCAN_EXT_ID_MAX : SLCAN_STD_ID_MAX) ||
        len != head + 2u * n_data) {
        return &self->err.bad_len;
    }
    for (i = 0u; i < n_data; i++) {
        uint32_t b;
        if (hex_n(s + head + 2u * i, 2u, &b) != 0) {
            return &self->err.bad_hex;
        }
        out->data[i] = (uint8_t)b;
    }
    if (ext || rtr) {
        return &self->err.ext_or_rtr;
    }
    for (; i < CAN_FD_MAX_LEN; i++) {
        out->data[i] = 0u;
    }
    out->id = id;
    out->len = (uint8_t)n_data;
    return NULL;
}

/* 1 if the line s (len characters, first one a command letter) is a well-formed command. */
static int command_ok(const char *s, unsigned len)
{
    uint32_t v;
    switch (s[0]) {
    case 'O':
    case 'C':
    case 'L':
    case 'V':
    case 'v':
    case 'N':
    case 'F':
        return len == 1u;
    case 'S':
        return len == 2u && s[1] >= '0' && s[1] <= '8';
    case 'Z':
    case 'X':
        return len == 2u && (s[1] == '0' || s[1] == '1');
    case 's':
        return len == 5u && hex_n(s + 1, 4u, &v) == 0;
    case 'M':
    case 'm':
        return len == 9u && hex_n(s + 1, 8u, &v) == 0;
    default:
        return 0;
    }
}

/* The complete, clean line of len >= 1 characters in self->line. */
static slcan_ev_t decode_line(slcan_rx_t *self, can_codec_frame_t *out)
{
    const char *s = self->line;
    const unsigned len = self->len;
    if (is_frame_kind(s[0])) {
        can_fd_frame_t f;
        uint32_t *bad = decode_frame(self, s, len, &f);
        unsigned i;
        if (bad != NULL) {
            inc(bad);
            return slcan_ev_none;
        }
        if (s[0] == 'd' || s[0] == 'b') {
            self->fd = f;
            self->fd_brs = (uint8_t)(s[0] == 'b');
            inc(&self->err.fd_frames);
            return slcan_ev_fd_frame;
        }
        if (out != NULL) {
            out->id = f.id;
            out->dlc = f.len;
            for (i = 0u; i < 8u; i++) {
                out->data[i] = f.data[i];
            }
        }
        inc(&self->err.frames);
        return slcan_ev_frame;
    }
    if (len == 1u && (s[0] == 'z' || s[0] == 'Z')) {
        inc(&self->err.acks);
        return slcan_ev_ack;
    }
    if (command_ok(s, len)) {
        inc(&self->err.cmds);
        return slcan_ev_cmd;
    }
    inc(&self->err.unknown);
    return slcan_ev_none;
}

slcan_ev_t slcan_rx_put(slcan_rx_t *self, uint8_t byte, can_codec_frame_t *out)
{
    const int started = self->len > 0u || self->overflow != 0u || self->bad != 0u;
    if (byte == (uint8_t)'\n') {
        return slcan_ev_none;
    }
    if (byte == (uint8_t)'\r') {
        slcan_ev_t ev = slcan_ev_none;
        inc(&self->err.lines);
        if (self->overflow != 0u) {
            inc(&self->err.too_long);
        } else if (self->bad != 0u) {
            inc(&self->err.bad_char);
        } else if (self->len == 0u) {
            inc(&self->err.acks);
            ev = slcan_ev_ack;
        } else {
            self->line[self->len] = '\0';
            ev = decode_line(self, out);
        }
        reset_line(self);
        return ev;
    }
    if (byte == (uint8_t)'\a' && !started) {
        inc(&self->err.naks);
        return slcan_ev_nak;
    }
    if (byte < 0x20u || byte > 0x7Eu) {
        self->bad = 1u;
    }
    if (self->len >= SLCAN_LINE_MAX) {
        self->overflow = 1u;
    } else {
        self->line[self->len] = (char)byte;
        self->len++;
    }
    return slcan_ev_none;
}

const char *slcan_rx_line(const slcan_rx_t *self)
{
    return self->line;
}

static const char hex_digits[16] = {'0', '1', '2', '3', '4', '5', '6', '7',
                                   '8', '9', 'A', 'B', 'C', 'D', 'E', 'F'};

/* Writes kind, the 3-digit id, the dlc digit, len data bytes, '\r' and a NUL into buf (the
 * caller checked that 5 + 2 len + 2 characters fit). The line's length without the NUL. */
static size_t encode_line(char kind, uint32_t id, unsigned dlc, const uint8_t *data, unsigned len,
                          char *buf)
{
    size_t k = 0u;
    unsigned i;
    buf[k++] = kind;
    buf[k++] = hex_digits[(id >> 8) & 0xFu];
    buf[k++] = hex_digits[(id >> 4) & 0xFu];
    buf[k++] = hex_digits[id & 0xFu];
    buf[k++] = hex_digits[dlc & 0xFu];
    for (i = 0u; i < len; i++) {
        buf[k++] = hex_digits[(unsigned)data[i] >> 4];
        buf[k++] = hex_digits[data[i] & 0xFu];
    }
    buf[k++] = '\r';
    buf[k] = '\0';
    return k;
}

size_t slcan_encode(const can_codec_frame_t *f, char *buf, size_t n)
{
    if (f->id > SLCAN_STD_ID_MAX || f->dlc > 8u || n < 5u + 2u * (size_t)f->dlc + 2u) {
        return 0u;
    }
    return encode_line('t', f->id, f->dlc, f->data, f->dlc, buf);
}

const can_fd_frame_t *slcan_rx_fd(const slcan_rx_t *self)
{
    return &self->fd;
}

int slcan_rx_fd_brs(const slcan_rx_t *self)
{
    return self->fd_brs != 0u;
}

size_t slcan_encode_fd(const can_fd_frame_t *f, int brs, char *buf, size_t n)
{
    const int dlc = fd_dlc_of(f->len);
    if (f->id > SLCAN_STD_ID_MAX || dlc < 0 || n < 5u + 2u * (size_t)f->len + 2u) {
        return 0u;
    }
    return encode_line(brs ? 'b' : 'd', f->id, (unsigned)dlc, f->data, f->len, buf);
}

unsigned slcan_period_chars(unsigned n_joints)
{
    if (n_joints == (unsigned)WIRE_N_JOINTS) {
        return (unsigned)(CAN_CODEC_CMD_FRAMES + CAN_CODEC_STATE_FRAMES) * SLCAN_FRAME_CHARS;
    }
    if (!can_fd_carries(n_joints)) {
        return 0u;
    }
    return 2u * 6u + 2u * (can_fd_cmd_len(n_joints) + can_fd_state_len(n_joints));
}

unsigned slcan_period_chars_auth(unsigned n_joints)
{
    if (n_joints < 1u || n_joints > (unsigned)WIRE_MAX_JOINTS) {
        return 0u;
    }
    return 2u * 6u + 2u * (can_fd_auth_cmd_len(n_joints) + can_fd_auth_state_len(n_joints));
}

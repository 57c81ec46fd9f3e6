/*
 * msgs/slcan.h - classic and CAN FD frames as Lawicel serial-line ASCII (SLCAN), the wire of a
 * controller board on a UART, as Linux slcand, python-can's `slcan` interface and USB-CAN
 * adapters in slcan mode speak it. Bare-metal clean (C99, no heap, stdio or OS calls, no
 * globals): the same code runs in the Cortex-M4F image and in the host's slcan:// link backend.
 *
 * Lines (each ends with '\r'; a '\n' anywhere is ignored, so "\r\n" and "\n\r" endings work):
 *   tIIILDD..   standard data frame: III = 11-bit id, 3 hex digits (<= 7FF); L = dlc 0..8;
 *               DD = L data bytes, 2 hex digits each (upper or lower case accepted, upper sent)
 *   dIIILDD..   standard CAN FD data frame without bit rate switch, bIIILDD.. with it (as
 *               python-can's slcan interface writes and reads them): L = one hex digit 0..F, the
 *               CAN FD DLC, for 0..8, 12, 16, 20, 24, 32, 48, 64 data bytes; delivered as
 *               slcan_ev_fd_frame (slcan_rx_fd, slcan_rx_fd_brs)
 *   DIIIIIIIILDD.. / BIIIIIIIILDD..  extended CAN FD frames: parsed and counted with the
 *               extended frames, never delivered
 *   TIIIIIIIILDD..  extended data frame (29-bit id): parsed and counted, never delivered (our
 *               DBC has standard ids only)
 *   rIIIL / RIIIIIIIIL  remote frames: counted, not delivered
 *   O C L Sn sxxyy V v N F Z0 Z1 Mxxxxxxxx mxxxxxxxx Xn  adapter commands (n one digit, x hex):
 *               delivered as slcan_ev_cmd so that a device can answer them ('\r' OK, '\a'
 *               error; V -> "V1013\r", N -> "N0001\r", F -> "F00\r")
 *   '\r' alone   an adapter's OK answer: slcan_ev_ack
 *   '\a'         an adapter's error answer (no '\r' follows it), at the start of a line:
 *               slcan_ev_nak; anywhere else it is a stray control character
 *   z Z (alone)  an adapter's transmit acknowledgement "z\r" / "Z\r": slcan_ev_ack
 * Bounds: a line longer than SLCAN_LINE_MAX characters is dropped whole (counted once, up to its
 * '\r'); a byte above 0x7E or a control character other than '\r', '\n', '\a' makes its line
 * bad; bad hex, a dlc above 8 (classic) or a length that disagrees with the dlc make a frame
 * bad. Every malformed line is counted in err and dropped; nothing blocks, the parser never
 * fails. Each line ended by '\r' counts in exactly one of: frames, fd_frames, too_long, bad_char,
 * bad_hex, bad_len, unknown, ext_or_rtr, cmds, or (empty, "z", "Z") acks; so lines = the sum of
 * those ten. A line that has several defects counts in the first that applies, in that order
 * (too_long, bad_char, then a frame's fields left to right: its length against the shortest, the id's hex, the dlc's hex, dlc
 * above 8 on a classic frame, id above its maximum, the length against the dlc, the data's hex).
 * Resynchronisation: the first '\r' after noise ends the noise's last line, so the frame line
 * after that '\r' is decoded whatever came before.
 *
 * Cost: slcan_rx_put is O(1) per byte (the frame is decoded at the '\r', O(line)).
 * slcan_encode writes at most SLCAN_FRAME_CHARS characters, slcan_encode_fd at most
 * SLCAN_FD_FRAME_CHARS.
 */
#ifndef MSGS_SLCAN_H
#define MSGS_SLCAN_H

#include <stddef.h>
#include <stdint.h>

#include "msgs/can_codec.h"
#include "msgs/can_fd_codec.h"

#define SLCAN_LINE_MAX 140u       /* longest line accepted, '\r' excluded (B + 8 + 1 + 128 = 138) */
#define SLCAN_FRAME_CHARS 22u     /* "tIIIL" + 16 hex + '\r': longest line slcan_encode writes */
#define SLCAN_FD_FRAME_CHARS 134u /* "bIIIL" + 128 hex + '\r': longest of slcan_encode_fd */

/* What one byte completed. */
typedef enum {
    slcan_ev_none = 0,   /* nothing complete yet (or a malformed line was dropped: see err) */
    slcan_ev_frame = 1,  /* a standard data frame: *out filled */
    slcan_ev_cmd = 2,    /* an adapter command line: slcan_rx_line() has it (without '\r') */
    slcan_ev_ack = 3,    /* '\r' alone, "z", "Z": the peer's OK */
    slcan_ev_nak = 4,    /* '\a': the peer's error */
    slcan_ev_fd_frame = 5 /* a standard CAN FD data frame ('d', 'b'): slcan_rx_fd() has it */
} slcan_ev_t;

/* Counters since slcan_rx_init; never cleared (saturate at UINT32_MAX). */
typedef struct {
    uint32_t lines;        /* lines ended by '\r' (any kind) */
    uint32_t frames;       /* standard data frames delivered */
    uint32_t too_long;     /* lines longer than SLCAN_LINE_MAX */
    uint32_t bad_char;     /* lines with a byte above 0x7E or a stray control character */
    uint32_t bad_hex;      /* frame lines with a non-hex digit */
    uint32_t bad_len;      /* frame lines whose length disagrees with the dlc, or dlc > 8 on a
                              classic frame, or id > 0x7FF (0x1FFFFFFF extended) */
    uint32_t unknown;      /* lines that are no frame and no command: an unknown first character,
                              or a command with a wrong argument ("S9", "O1", a short "M") */
    uint32_t ext_or_rtr;   /* extended (classic or FD) or remote frames (not delivered) */
    uint32_t cmds;         /* adapter command lines delivered */
    uint32_t acks;         /* '\r' alone, "z", "Z" received */
    uint32_t naks;         /* '\a' received at the start of a line (not a line: no '\r') */
    uint32_t fd_frames;    /* standard CAN FD data frames delivered ('d' and 'b') */
} slcan_err_t;

/* Caller-owned receiver: one per byte stream. */
typedef struct {
    char line[SLCAN_LINE_MAX + 1u];
    uint8_t len;           /* characters of the current line stored in line[] */
    uint8_t overflow;      /* the current line is too long: drop it up to its '\r' */
    uint8_t bad;           /* the current line had a bad character */
    uint8_t fd_brs;        /* the last FD frame was a 'b' line (bit rate switch) */
    can_fd_frame_t fd;     /* the last FD frame delivered */
    slcan_err_t err;
} slcan_rx_t;

void slcan_rx_init(slcan_rx_t *self);

/* Feeds one byte. On slcan_ev_frame *out holds the classic frame (out may be NULL: then it is only
 * counted); on slcan_ev_fd_frame slcan_rx_fd() has the CAN FD frame. Never fails. */
slcan_ev_t slcan_rx_put(slcan_rx_t *self, uint8_t byte, can_codec_frame_t *out);

/* The last command line delivered (slcan_ev_cmd), NUL-terminated, without '\r'; valid until the
 * next slcan_rx_put. "" before the first command. */
const char *slcan_rx_line(const slcan_rx_t *self);

/* Writes frame f as "tIIIL" + data + '\r' into buf (n bytes; the line and a NUL after it must fit,
 * SLCAN_FRAME_CHARS + 1 always do). Returns the number of characters (5 + 2 dlc + 1, without the
 * NUL), or 0 when n is too small, f->id > 0x7FF or f->dlc > 8 (nothing written). Upper-case hex. */
size_t slcan_encode(const can_codec_frame_t *f, char *buf, size_t n);

/* The last CAN FD frame delivered (slcan_ev_fd_frame): id, len (a CAN FD length) and data, the
 * bytes from len on 0; valid until the next slcan_rx_put that delivers an FD frame. All zero
 * before the first. slcan_rx_fd_brs: 1 when that frame came as a 'b' line, 0 for 'd'. */
const can_fd_frame_t *slcan_rx_fd(const slcan_rx_t *self);
int slcan_rx_fd_brs(const slcan_rx_t *self);

/* Writes the CAN FD frame f as "bIIIL" (brs != 0) or "dIIIL" + data + '\r' into buf (n bytes; the
 * line and a NUL must fit, SLCAN_FD_FRAME_CHARS + 1 always do). L is the DLC digit of f->len.
 * Returns the number of characters (5 + 2 len + 1, without the NUL), or 0 when n is too small,
 * f->id > 0x7FF or f->len is no CAN FD length (0..8, 12, 16, 20, 24, 32, 48, 64; nothing written).
 * Upper-case hex. */
size_t slcan_encode_fd(const can_fd_frame_t *f, int brs, char *buf, size_t n);

/* Characters (each 10 bits on an 8N1 UART) of one period's lines for n_joints joints, the command
 * and the state together: 2 joints the classic frames of msgs/robot.dbc (2 + 4 lines of
 * SLCAN_FRAME_CHARS = 132), 1, 3, 4 one 'b' line each way of the CAN FD frames of
 * msgs/robot_fd.dbc (5 + 2 len + 1 characters each: 84, 116, 156); 0 for another count. */
unsigned slcan_period_chars(unsigned n_joints);

/* The same with #auth= (docs/wire.md "Authentication (CAN FD)"): every count, two included, one
 * 'b' line each way of the authenticated frames CMD_A<n> / STATE_A<n> (6 + 2 len characters:
 * 116, 124, 172, 172 for 1..4 joints); 0 for another count. */
unsigned slcan_period_chars_auth(unsigned n_joints);

#endif /* MSGS_SLCAN_H */

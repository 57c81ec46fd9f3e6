/* msgs/link/link_lcm.c - the LCM backend of link.h (lcm-gen types of msgs/lcm/): link_ops_lcm,
 * lcm://PROVIDER (link_impl.h). Nothing under -DLINK_NO_LCM. */
#ifndef LINK_NO_LCM
#include <arpa/inet.h>
#include <errno.h>
#include <netinet/in.h>
#include <poll.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <unistd.h>

#include <lcm/lcm.h>
#include <sodium.h>

#include "msgs/link/link_auth.h"
#include "msgs/link/link_impl.h"
#include "msgs/seq_guard.h"
#include "robot_joint_cmd_n_t.h"
#include "robot_joint_cmd_t.h"
#include "robot_joint_state_n_t.h"
#include "robot_joint_state_t.h"
#include "robot_status_t.h"
#include "robot_timing_t.h"

/* Data ids (only used to tell the four E2E states apart; the LCM fingerprint at the head of the
 * encoded message already binds the CRC to the message type). */
enum { tx_cmd = 0, tx_state = 1, tx_status = 2, tx_timing = 3, tx_n = 4 };

#define ENC_BUF_MAX 256
/* Largest accepted counter step (2 messages lost), as on CAN. */
#define LCM_MAX_DELTA 3u

/* The freshness window on the received seq (msgs/seq_guard.h), judged before the E2E counter so
 * that a replayed or forged message never moves the counter's reference: a step of up to 1000
 * ahead (1 s of periods: late wake-ups and losses), a jump or a step back adopted after 3
 * confirmations once the reference was quiet for 100 ms (a restart of the peer). */
static const seq_guard_cfg_t lcm_seq_cfg = {1000u, 3u, 100u * 1000000u};

/* Authentication (docs/wire.md "Authentication"): a tag over the encoded message (fingerprint,
 * every field, the seq and counter as the freshness value, the CRC), appended after the encoding
 * as AUTOSAR SecOC appends a truncated MAC. Two kinds, chosen by the URL:
 *   "#auth=KEYFILE"       SipHash-2-4 (libsodium crypto_shorthash, a keyed PRF), its 64-bit
 *                         output as the tag: LCM_TAG_SIP bytes; the SipHash key is derived from
 *                         the file's 32-byte key at open (keyed BLAKE2b of sip_key_label);
 *   "#auth_hmac=KEYFILE"  crypto_auth (HMAC-SHA-512-256) truncated to LCM_TAG_HMAC bytes, the
 *                         earlier kind, kept for the before/after figures of `make bench`. */
#define LCM_TAG_SIP 8u
#define LCM_TAG_HMAC 16u
#define LCM_TAG_MAX 16u
enum { mac_none = 0, mac_siphash = 1, mac_hmac = 2 };
/* Commands sent remembered to tell our own commands from another sender's (controller role). */
#define LCM_SENT_RING 4096u /* commands remembered, by seq: 4 s at 1 kHz. Our own commands come
                              * back on the multicast group; on a host whose wake-ups are 10-70 ms
                              * late the echo can lag by that much, so a short memory would call
                              * our own echo foreign (a false second master) */

/* Our own command's echo arrives within this (the loop's wake-up lag, 10-70 ms on a stock
 * kernel, with margin): a copy of one of our commands arriving later was sent again by someone
 * else (a replay): foreign. "Arrives" is liblcm's receive stamp of the message (recv_utime:
 * taken when its receive thread reads the datagram, CLOCK_REALTIME), not the time this link
 * handles it: a loop that reads its own echo late (a stalled wake-up) does not make it foreign. */
#define LCM_ECHO_MAX_NS 500000000ull
#define LCM_SENT_COPIES 4u /* distinct encodings of one seq remembered (first + 3 latest) */
/* Usable states remembered by seq (controller role) to tell a second plant: a later well-formed
 * state with one of these seqs and other content conflicts (16 periods: a forged state racing the
 * genuine one is at most a few periods apart from it). */
#define LCM_SEEN_RING 16u

/* Where a message type's crc field sits in its LCM encoding. The generated encoders write the
 * 8-byte type fingerprint, then the fields in declaration order, big-endian; crc is the last
 * field of every type in msgs/lcm/, so today crc_off = size - 4 for all four. The layout is not
 * assumed: layout_of_T finds it at open time by encoding a zeroed message twice, with crc 0 and
 * with crc -1, and taking the 4 bytes that differ. */
typedef struct {
    size_t size;    /* encoded length, bytes (the types have no variable-length field) */
    size_t crc_off; /* offset of the 4 crc bytes (big-endian int32) in the encoding */
} lcm_layout_t;

typedef struct {
    lcm_t *lcm;
    e2e_tx_t tx[tx_n];
    lcm_layout_t lay[tx_n];      /* per data id */
    e2e_rx_t rx;                 /* for the one message type this role receives */
    int have;                    /* a usable message is waiting in cmd/state */
    uint32_t rejected_since;     /* rejected while waiting for it */
    uint64_t rx_ns;
    e2e_status_t st;
    wire_cmd_t cmd;
    wire_state_t state;
    link_t *owner;
    lcm_subscription_t *sub;     /* the raw subscription to the role's channel */
    seq_guard_t guard;           /* freshness window on the received seq */
    int auth;                    /* mac_none, mac_siphash or mac_hmac: messages carry a tag */
    size_t tag_len;              /* its length, bytes (LCM_TAG_SIP, LCM_TAG_HMAC) */
    unsigned char key[crypto_auth_KEYBYTES];          /* the file's key (mac_hmac) */
    unsigned char sip_key[crypto_shorthash_KEYBYTES]; /* derived from it (mac_siphash) */
    lcm_subscription_t *own_sub; /* its own channel: commands (controller: a second master),
                                    states (plant: a second plant) */
    unsigned own_id;             /* tx_cmd (controller) or tx_state (plant): the type it sends */
    int (*own_seq)(const uint8_t *enc, int size, uint32_t *seq); /* the seq of an encoding of
                                    the own type (seq_of_T of the link's joint count) */
    seq_guard_result_t last_guard; /* the freshness verdict of the last CRC-valid message */
    uint32_t seen_seq[LCM_SEEN_RING]; /* controller: usable states at seq % LCM_SEEN_RING: seq, */
    uint8_t seen_enc[LCM_SEEN_RING][ENC_BUF_MAX]; /* ... and their encoding as received */
    uint8_t seen_have[LCM_SEEN_RING];
    uint8_t state_content[ENC_BUF_MAX]; /* 1 at the bytes of a state's encoding that are its
                                           content: not t_send_ns, e2e_counter, crc (open) */
    uint32_t sent_seq[LCM_SENT_RING]; /* the messages sent, at seq % LCM_SENT_RING: seq, the CRC */
    uint32_t sent_crc[LCM_SENT_RING][LCM_SENT_COPIES]; /* the CRCs it went out with: the first
                                          send, lockstep re-sends (new stamp), injected copies */
    uint8_t sent_have[LCM_SENT_RING];
    uint8_t sent_n[LCM_SENT_RING];       /* distinct encodings of the slot's seq sent (saturating) */
    uint64_t sent_ns[LCM_SENT_RING];     /* when seq was last sent */
} lcm_impl_t;

/* Is there a route for the udpm group? LCM itself only prints its advice to stderr, so probe the
 * same way it fails: connect() a UDP socket to the group. */
static int udpm_route_missing(const char *provider)
{
    char host[64];
    const char *p = provider + strlen("udpm://");
    size_t n = strcspn(p, ":?");
    struct sockaddr_in sa;
    int fd, rc, missing = 0;
    if (n == 0u || n >= sizeof host) {
        return 0;
    }
    memcpy(host, p, n);
    host[n] = '\0';
    memset(&sa, 0, sizeof sa);
    sa.sin_family = AF_INET;
    sa.sin_port = htons(7667);
    if (inet_pton(AF_INET, host, &sa.sin_addr) != 1) {
        return 0;
    }
    fd = socket(AF_INET, SOCK_DGRAM, 0);
    if (fd < 0) {
        return 0;
    }
    rc = connect(fd, (const struct sockaddr *)&sa, sizeof sa);
    if (rc != 0 && (errno == ENETUNREACH || errno == EHOSTUNREACH)) {
        missing = 1;
    }
    (void)close(fd);
    return missing;
}

static uint32_t u32_of(int32_t v)
{
    return (uint32_t)v;
}
/* uint32 -> int32 with the same bits, without implementation-defined conversion. */
static int32_t i32_of(uint32_t v)
{
    return v <= (uint32_t)INT32_MAX ? (int32_t)v : (int32_t)(v - 2147483648u) - INT32_MAX - 1;
}
static int16_t i16_of(uint16_t v)
{
    return v <= 32767u ? (int16_t)v : (int16_t)((int32_t)v - 65536);
}

/* The CRC-32 of a message is over its LCM encoding with the crc bytes zero (so it covers the
 * type fingerprint and every field). crc_of_encoding computes it over n encoded bytes without
 * changing them; seal_encoding writes it into its place, big-endian as LCM writes an int32. */
static uint32_t crc_of_encoding(const lcm_layout_t *lay, const uint8_t *enc)
{
    uint8_t buf[ENC_BUF_MAX];
    memcpy(buf, enc, lay->size);
    memset(&buf[lay->crc_off], 0, 4u);
    return e2e_crc32(buf, lay->size);
}

/* The tag of the n encoded bytes at enc under im's key, im->tag_len bytes into tag:
 * SipHash-2-4's 8 bytes, or crypto_auth's first LCM_TAG_HMAC bytes. */
static void mac_of(const lcm_impl_t *im, const uint8_t *enc, size_t n, uint8_t *tag)
{
    if (im->auth == mac_siphash) {
        (void)crypto_shorthash(tag, enc, n, im->sip_key);
    } else {
        unsigned char full[crypto_auth_BYTES];
        (void)crypto_auth(full, enc, n, im->key);
        memcpy(tag, full, LCM_TAG_HMAC);
    }
}

/* 1 when the n bytes at rx are an encoding of lay->size bytes followed by its valid tag
 * (compared in constant time). */
static int mac_ok(const lcm_impl_t *im, const lcm_layout_t *lay, const uint8_t *rx, size_t n)
{
    uint8_t tag[LCM_TAG_MAX];
    if (n != lay->size + im->tag_len) {
        return 0;
    }
    mac_of(im, rx, lay->size, tag);
    return sodium_memcmp(tag, rx + lay->size, im->tag_len) == 0;
}

static void seal_encoding(const lcm_layout_t *lay, uint8_t *enc)
{
    const uint32_t crc = e2e_crc32(enc, lay->size); /* crc bytes are 0: encoded with crc = 0 */
    uint8_t *p = &enc[lay->crc_off];
    p[0] = (uint8_t)(crc >> 24);
    p[1] = (uint8_t)(crc >> 16);
    p[2] = (uint8_t)(crc >> 8);
    p[3] = (uint8_t)crc;
}

/* Does enc (n bytes) start with the 8-byte big-endian fingerprint hash? */
static int has_fingerprint(const uint8_t *enc, size_t n, int64_t hash)
{
    const uint64_t h = (uint64_t)hash;
    unsigned i;
    if (n < 8u) {
        return 0;
    }
    for (i = 0u; i < 8u; i++) {
        if (enc[i] != (uint8_t)(h >> (56u - 8u * i))) {
            return 0;
        }
    }
    return 1;
}

/* Per lcm-gen type T:
 * layout_of_T: its lcm_layout_t (see there); -1 if the encoding is longer than ENC_BUF_MAX or
 *   the crc field is not 4 adjacent bytes.
 * encode_T: the message to send, with the next counter of tx and its CRC, encoded once into
 *   enc (ENC_BUF_MAX bytes): crc = 0 is encoded, the CRC taken over those bytes and patched in.
 *   Returns the length, or -1 (nothing to send) when it cannot be encoded.
 * decode_T (DEFINE_DECODE, for the two received types): classify the received bytes: 1 when
 *   they decode into *m with exactly the layout's size; 0 counted undecodable (no fingerprint
 *   of T, or T's fingerprint and no valid T) or wrong_length (T's fingerprint and a length
 *   other than T's: truncated or trailing bytes). */
#define DEFINE_CODEC(T)                                                                        \
    static int layout_of_##T(lcm_layout_t *lay)                                                \
    {                                                                                          \
        uint8_t a[ENC_BUF_MAX], b[ENC_BUF_MAX];                                                \
        T m;                                                                                   \
        int n;                                                                                 \
        size_t i, first = 0u, diff = 0u;                                                       \
        memset(&m, 0, sizeof m);                                                               \
        n = T##_encoded_size(&m);                                                              \
        if (n <= 0 || n > ENC_BUF_MAX || T##_encode(a, 0, n, &m) != n) {                       \
            return -1;                                                                         \
        }                                                                                      \
        m.crc = -1;                                                                            \
        if (T##_encode(b, 0, n, &m) != n) {                                                    \
            return -1;                                                                         \
        }                                                                                      \
        for (i = 0u; i < (size_t)n; i++) {                                                     \
            if (a[i] != b[i]) {                                                                \
                first = diff == 0u ? i : first;                                                \
                diff++;                                                                        \
            }                                                                                  \
        }                                                                                      \
        if (diff != 4u || a[first + 3u] == b[first + 3u]) {                                    \
            return -1;                                                                         \
        }                                                                                      \
        lay->size = (size_t)n;                                                                 \
        lay->crc_off = first;                                                                  \
        return 0;                                                                              \
    }                                                                                          \
    static int encode_##T(lcm_impl_t *im, unsigned id, T *m, uint8_t *enc)                     \
    {                                                                                          \
        const lcm_layout_t *lay = &im->lay[id];                                                \
        m->e2e_counter = (int8_t)e2e_tx_next_counter(&im->tx[id]);                             \
        m->crc = 0;                                                                            \
        if (T##_encoded_size(m) != (int)lay->size ||                                           \
            T##_encode(enc, 0, (int)lay->size, m) != (int)lay->size) {                         \
            return -1;                                                                         \
        }                                                                                      \
        seal_encoding(lay, enc);                                                               \
        if (im->auth != mac_none) {                                                            \
            mac_of(im, enc, lay->size, enc + lay->size);                                       \
            return (int)(lay->size + im->tag_len);                                             \
        }                                                                                      \
        return (int)lay->size;                                                                 \
    }
#define DEFINE_DECODE(T)                                                                       \
    static int decode_##T(lcm_impl_t *im, const lcm_layout_t *lay, const lcm_recv_buf_t *rb,   \
                          T *m)                                                                \
    {                                                                                          \
        link_t *owner = im->owner;                                                             \
        const uint8_t *d = rb->data;                                                           \
        size_t n = rb->data_size;                                                              \
        const int mine = has_fingerprint(d, n, __##T##_get_hash());                            \
        if (mine && im->auth != mac_none && (n == lay->size || n == lay->size + im->tag_len)) { \
            if (!mac_ok(im, lay, d, n)) {                                                      \
                owner->stats.bad_mac++;                                                        \
                return 0;                                                                      \
            }                                                                                  \
            n = lay->size;                                                                     \
        }                                                                                      \
        if (mine && n != lay->size) {                                                          \
            owner->stats.wrong_length++;                                                       \
            return 0;                                                                          \
        }                                                                                      \
        if (!mine || T##_decode(d, 0, (int)n, m) != (int)n) {                                  \
            owner->stats.undecodable++;                                                        \
            return 0;                                                                          \
        }                                                                                      \
        (void)T##_decode_cleanup(m);                                                           \
        return 1;                                                                              \
    }
/* seq_of_T: 1 and *seq when the size bytes at enc decode as a T (the injector's units), else 0. */
#define DEFINE_SEQ_OF(T)                                                                       \
    static int seq_of_##T(const uint8_t *enc, int size, uint32_t *seq)                         \
    {                                                                                          \
        T m;                                                                                   \
        if (T##_decode(enc, 0, size, &m) != size) {                                            \
            return 0;                                                                          \
        }                                                                                      \
        *seq = u32_of(m.seq);                                                                  \
        return 1;                                                                              \
    }
/* The joint count a decoded message carries: the two-joint types have no field for it. */
#define NJ_TWO(m) ((unsigned)WIRE_N_JOINTS)
#define NJ_FIELD(m) ((unsigned)(uint8_t)(m).n_joints)
DEFINE_CODEC(robot_joint_cmd_t)
DEFINE_CODEC(robot_joint_state_t)
DEFINE_CODEC(robot_joint_cmd_n_t)
DEFINE_CODEC(robot_joint_state_n_t)
DEFINE_CODEC(robot_status_t)
DEFINE_CODEC(robot_timing_t)
DEFINE_DECODE(robot_joint_cmd_t)
DEFINE_DECODE(robot_joint_state_t)
DEFINE_DECODE(robot_joint_cmd_n_t)
DEFINE_DECODE(robot_joint_state_n_t)
DEFINE_SEQ_OF(robot_joint_cmd_t)
DEFINE_SEQ_OF(robot_joint_state_t)
DEFINE_SEQ_OF(robot_joint_cmd_n_t)
DEFINE_SEQ_OF(robot_joint_state_n_t)

/* The E2E verdict on a received message: the CRC, then the seq's freshness window (an old or
 * too far ahead seq is wrong_sequence and leaves the counter's reference alone; an adopted
 * restart waits for its first counter again), then the counter. */
static e2e_status_t check(lcm_impl_t *im, int crc_ok, int8_t counter, uint32_t seq,
                          uint64_t sent_ns)
{
    e2e_status_t st;
    if (crc_ok) {
        const seq_guard_result_t g = seq_guard_update_sent(&im->guard, seq, link_now_ns(), sent_ns);
        im->last_guard = g;
        im->owner->stats.interleaved = im->guard.interleaved;
        if (g == seq_guard_old || g == seq_guard_jump) {
            im->owner->stats.stale_seq++;
            crc_ok = -1;
        } else if (g == seq_guard_resync) {
            e2e_rx_reset(&im->rx);
        }
    }
    if (crc_ok < 0) {
        st = e2e_status_wrong_sequence;
        im->rx.count[st]++;
    } else {
        st = e2e_rx_update(&im->rx, crc_ok, (uint8_t)counter);
    }
    link_count_e2e(im->owner, st);
    if (!e2e_status_usable(st)) {
        im->owner->stats.rejected++;
        im->rejected_since++;
    }
    return st;
}

/* The usable message's fields into im (a handler has checked its E2E protection and its joint
 * count): the link's n_joints joints, the entries from there on 0. One macro serves the two-joint
 * and the n-joint type of a direction (the same field names). */
#define COPY_CMD(im, m)                                                                            \
    do {                                                                                           \
        unsigned j_;                                                                               \
        memset(&(im)->cmd, 0, sizeof (im)->cmd);                                                   \
        (im)->cmd.seq = u32_of((m)->seq);                                                          \
        (im)->cmd.t_send_ns = (uint64_t)(m)->t_send_ns;                                            \
        (im)->cmd.n_joints = (im)->owner->n_joints;                                                \
        for (j_ = 0u; j_ < (im)->owner->n_joints; j_++) {                                          \
            (im)->cmd.mode[j_] = (uint8_t)(m)->mode[j_];                                           \
            (im)->cmd.u[j_] = (m)->u[j_];                                                          \
        }                                                                                          \
        (im)->cmd.flags = (uint8_t)(m)->flags;                                                     \
    } while (0)
#define COPY_STATE(im, m)                                                                          \
    do {                                                                                           \
        unsigned j_;                                                                               \
        memset(&(im)->state, 0, sizeof (im)->state);                                               \
        (im)->state.seq = u32_of((m)->seq);                                                        \
        (im)->state.cmd_seq = u32_of((m)->cmd_seq);                                                \
        (im)->state.t_cmd_rx_ns = (uint64_t)(m)->t_cmd_rx_ns;                                      \
        (im)->state.t_send_ns = (uint64_t)(m)->t_send_ns;                                          \
        (im)->state.n_joints = (im)->owner->n_joints;                                              \
        for (j_ = 0u; j_ < (im)->owner->n_joints; j_++) {                                          \
            (im)->state.enc_gray[j_] = (uint16_t)(m)->enc_gray[j_];                                \
            (im)->state.enc_incr_counts[j_] = (m)->enc_incr_counts[j_];                            \
        }                                                                                          \
        for (j_ = 0u; j_ < (unsigned)WIRE_N_JOINTS; j_++) {                                        \
            (im)->state.wheel_counts[j_] = (m)->wheel_counts[j_];                                  \
            (im)->state.force_raw[j_] = (m)->force_raw[j_];                                        \
        }                                                                                          \
        (im)->state.status = (uint16_t)(m)->status;                                                \
    } while (0)

/* The raw LCM handler of message type T (on_cmd, on_state), given the bytes as they arrived:
 * decode_T (length and fingerprint, counted when refused), then the CRC-32 over those bytes; a
 * message with a valid CRC and another joint count than the link's (NJ) is counted in
 * wrong_joints and goes no further (it touches no E2E or freshness state); then the E2E check
 * (check); a usable message is copied (COPY) and waits for wait_usable with its arrival time and
 * status. Nothing is printed. */
#define DEFINE_HANDLER(NAME, T, ID, COPY, NOTE, NJ)                                                \
    static void NAME(const lcm_recv_buf_t *rbuf, const char *channel, void *user)                  \
    {                                                                                              \
        lcm_impl_t *im = user;                                                                     \
        T m;                                                                                       \
        e2e_status_t st;                                                                           \
        int crc_ok;                                                                                \
        (void)channel;                                                                             \
        if (!decode_##T(im, &im->lay[ID], rbuf, &m)) {                                             \
            return;                                                                                \
        }                                                                                          \
        crc_ok = crc_of_encoding(&im->lay[ID], rbuf->data) == u32_of(m.crc);                       \
        if (crc_ok && NJ(m) != im->owner->n_joints) {                                              \
            im->owner->stats.wrong_joints++;                                                       \
            return;                                                                                \
        }                                                                                          \
        st = check(im, crc_ok, m.e2e_counter, u32_of(m.seq), (uint64_t)m.t_send_ns);               \
        NOTE(im, u32_of(m.seq), rbuf->data, st);                                                   \
        if (!e2e_status_usable(st)) {                                                              \
            return;                                                                                \
        }                                                                                          \
        COPY(im, &m);                                                                              \
        im->rx_ns = link_now_ns();                                                                 \
        im->st = st;                                                                               \
        im->have = 1;                                                                              \
    }
/* The content bytes of a state's encoding (state_content_T): the bytes that do not change when
 * t_send_ns, e2e_counter and crc do (a lockstep re-send of a state changes exactly these), found
 * by encoding a zeroed state and one with those three fields all ones. 0, or -1 if it cannot be
 * encoded. */
#define DEFINE_CONTENT_MASK(T)                                                                     \
    static int state_content_##T(lcm_impl_t *im)                                                   \
    {                                                                                              \
        uint8_t a[ENC_BUF_MAX], b[ENC_BUF_MAX];                                                    \
        T z, o;                                                                                    \
        const int n = (int)im->lay[tx_state].size;                                                 \
        memset(&z, 0, sizeof z);                                                                   \
        o = z;                                                                                     \
        o.t_send_ns = -1;                                                                          \
        o.e2e_counter = -1;                                                                        \
        o.crc = -1;                                                                                \
        if (T##_encode(a, 0, n, &z) != n || T##_encode(b, 0, n, &o) != n) {                        \
            return -1;                                                                             \
        }                                                                                          \
        for (int j = 0; j < n; ++j) {                                                              \
            im->state_content[j] = (uint8_t)(a[j] == b[j]);                                        \
        }                                                                                          \
        return 0;                                                                                  \
    }
DEFINE_CONTENT_MASK(robot_joint_state_t)
DEFINE_CONTENT_MASK(robot_joint_state_n_t)

/* Controller: a second plant by content. A usable state is remembered by seq (its encoding, a
 * copy: cheaper per message than a digest); a later CRC-valid state repeating (or behind) the
 * reference whose seq is remembered with other content bytes is a second state for that seq:
 * counted in conflicting_states. The same content again is not. */
static void note_state(lcm_impl_t *im, uint32_t seq, const void *data, e2e_status_t st)
{
    const unsigned i = seq % LCM_SEEN_RING;
    const size_t n = im->lay[tx_state].size;
    if (st == e2e_status_wrong_crc) {
        return;
    }
    if (e2e_status_usable(st)) {
        memcpy(im->seen_enc[i], data, n);
        im->seen_seq[i] = seq;
        im->seen_have[i] = 1u;
    } else if ((im->last_guard == seq_guard_repeated || im->last_guard == seq_guard_old) &&
               im->seen_have[i] && im->seen_seq[i] == seq) {
        const uint8_t *d = data;
        for (size_t j = 0; j < n; ++j) {
            if (im->state_content[j] && d[j] != im->seen_enc[i][j]) {
                im->owner->stats.conflicting_states++;
                return;
            }
        }
    }
}

static void note_cmd(lcm_impl_t *im, uint32_t seq, const void *data, e2e_status_t st)
{
    (void)im;
    (void)seq;
    (void)data;
    (void)st;
}

DEFINE_HANDLER(on_cmd, robot_joint_cmd_t, tx_cmd, COPY_CMD, note_cmd, NJ_TWO)
DEFINE_HANDLER(on_state, robot_joint_state_t, tx_state, COPY_STATE, note_state, NJ_TWO)
DEFINE_HANDLER(on_cmd_n, robot_joint_cmd_n_t, tx_cmd, COPY_CMD, note_cmd, NJ_FIELD)
/* The n-joint state: COPY_STATE and the camera's image (wire_image_t; the points from n_points
 * on and a count beyond WIRE_MAX_POINTS are dropped: n_points saturates at the maximum). */
#define COPY_STATE_N(im, m)                                                                        \
    do {                                                                                           \
        unsigned p_;                                                                               \
        COPY_STATE(im, m);                                                                         \
        (im)->state.img.n_points =                                                                 \
            (uint8_t)((m)->n_points < 0 ? 0 : (m)->n_points > WIRE_MAX_POINTS ? WIRE_MAX_POINTS    \
                                                                                 : (m)->n_points); \
        (im)->state.img.frame = u32_of((m)->frame);                                                \
        for (p_ = 0u; p_ < (im)->state.img.n_points; p_++) {                                       \
            (im)->state.img.pt_status[p_] = (uint8_t)(m)->pt_status[p_];                           \
            (im)->state.img.xy[p_][0] = (m)->img_xy[2u * p_];                                      \
            (im)->state.img.xy[p_][1] = (m)->img_xy[2u * p_ + 1u];                                 \
        }                                                                                          \
    } while (0)
DEFINE_HANDLER(on_state_n, robot_joint_state_n_t, tx_state, COPY_STATE_N, note_state, NJ_FIELD)

/* The echo check on the role's own channel (controller: commands, plant: states), every message
 * of its own type there included its own ones (multicast loops them back). A well-formed message
 * (valid CRC; with #auth= a valid MAC, else it only counts in bad_mac) whose (seq, CRC) is not one
 * this link sent (LCM_SENT_RING by seq), or is one of its own but arrives more than
 * LCM_ECHO_MAX_NS after it was sent (a replay), came from another sender: counted in foreign_cmds
 * (a second master) or foreign_states (a second plant). rx_ns: when it arrived (CLOCK_MONOTONIC,
 * from liblcm's receive stamp; an arrival stamped before the send, by the 1 us resolution, is
 * taken as at the send). */
static void judge_own(lcm_impl_t *im, uint32_t seq, uint32_t crc, uint64_t rx_ns)
{
    const unsigned i = seq % LCM_SENT_RING;
    const uint64_t age = rx_ns > im->sent_ns[i] ? rx_ns - im->sent_ns[i] : 0u;
    if (im->sent_have[i] && im->sent_seq[i] == seq && age <= LCM_ECHO_MAX_NS) {
        const unsigned n = im->sent_n[i] < LCM_SENT_COPIES ? im->sent_n[i] : LCM_SENT_COPIES;
        for (unsigned k = 0; k < n; ++k) {
            if (im->sent_crc[i][k] == crc) {
                return; /* our own, echoed by the group within the echo window */
            }
        }
    }
    if (im->owner->role == link_role_plant) {
        im->owner->stats.foreign_states++;
    } else {
        im->owner->stats.foreign_cmds++;
    }
}

/* When a message arrived, CLOCK_MONOTONIC: liblcm's recv_utime (CLOCK_REALTIME us) converted;
 * the time now when it has none. */
static uint64_t arrival_ns(const lcm_recv_buf_t *rbuf)
{
    return link_realtime_to_mono_ns(rbuf->recv_utime > 0 ? (uint64_t)rbuf->recv_utime * 1000u : 0u);
}

/* The handlers of the own channel: decode (a wrong MAC counts in bad_mac, no second sender), the
 * CRC (a corrupted message is a fault, judged by E2E where it is received), then judge_own. */
#define DEFINE_OWN_HANDLER(NAME, T, ID)                                                            \
    static void NAME(const lcm_recv_buf_t *rbuf, const char *channel, void *user)                  \
    {                                                                                              \
        lcm_impl_t *im = user;                                                                     \
        T m;                                                                                       \
        (void)channel;                                                                             \
        if (decode_##T(im, &im->lay[ID], rbuf, &m) &&                                              \
            crc_of_encoding(&im->lay[ID], rbuf->data) == u32_of(m.crc)) {                          \
            judge_own(im, u32_of(m.seq), u32_of(m.crc), arrival_ns(rbuf));                         \
        }                                                                                          \
    }
DEFINE_OWN_HANDLER(on_own_cmd, robot_joint_cmd_t, tx_cmd)
DEFINE_OWN_HANDLER(on_own_state, robot_joint_state_t, tx_state)
DEFINE_OWN_HANDLER(on_own_cmd_n, robot_joint_cmd_n_t, tx_cmd)
DEFINE_OWN_HANDLER(on_own_state_n, robot_joint_state_n_t, tx_state)

/* Remembers a message of the role's own type about to be sent (its seq and the CRC in its
 * encoding). */
static void remember_sent(lcm_impl_t *im, uint32_t seq, const uint8_t *enc)
{
    const uint8_t *p = &enc[im->lay[im->own_id].crc_off];
    const uint32_t crc = (uint32_t)p[0] << 24 | (uint32_t)p[1] << 16 | (uint32_t)p[2] << 8 | (uint32_t)p[3];
    const unsigned i = seq % LCM_SENT_RING;
    im->sent_ns[i] = link_now_ns();
    if (!im->sent_have[i] || im->sent_seq[i] != seq) {
        im->sent_seq[i] = seq;
        im->sent_crc[i][0] = crc; /* the first send of seq */
        im->sent_n[i] = 1u;
        im->sent_have[i] = 1u;
        return;
    }
    for (unsigned k = 0; k < (im->sent_n[i] < LCM_SENT_COPIES ? im->sent_n[i] : LCM_SENT_COPIES); ++k) {
        if (im->sent_crc[i][k] == crc) {
            return; /* the same bytes again (an injected repeat or a delayed copy) */
        }
    }
    /* another encoding of seq (a re-send with a new stamp): kept; past LCM_SENT_COPIES the
     * re-sends take slots 1.. in turn (the first send's stays) */
    const unsigned n = im->sent_n[i];
    im->sent_crc[i][n < LCM_SENT_COPIES ? n : 1u + (n - 1u) % (LCM_SENT_COPIES - 1u)] = crc;
    im->sent_n[i] = (uint8_t)(n < 255u ? n + 1u : n);
}

/* The SipHash-2-4 key from the file's 32-byte key: keyed BLAKE2b (crypto_generichash) of a fixed
 * label, 16 bytes, so the two tag kinds never use one key for two functions. Once per open. */
static const char sip_key_label[] = "robot-bench lcm siphash24 key";

/* "#auth=KEYFILE" / "#auth_hmac=KEYFILE" at the end of the URL (kind: mac_siphash, mac_hmac):
 * the key file's key (msgs/link/link_auth.h: mode 0600, 64 hex digits or 32 bytes) and the
 * SipHash key derived from it. Returns 0, or -1 with a one-line reason. */
static int load_key(lcm_impl_t *im, const char *path, int kind, char *err, size_t err_len)
{
    if (link_auth_load_key("lcm", path, im->key, err, err_len) != 0) {
        return -1;
    }
    if (link_auth_derive(im->key, sip_key_label, im->sip_key) != 0) {
        (void)snprintf(err, err_len, "lcm: auth: cannot derive the SipHash key");
        return -1;
    }
    im->auth = kind;
    im->tag_len = kind == mac_siphash ? LCM_TAG_SIP : LCM_TAG_HMAC;
    return 0;
}

/* The provider schemes liblcm 1.5.3 registers in lcm_create (lcm.c: udpm, file, tcpq, mpudpm,
 * memq). lcm_create prints its own line to stderr for an unknown scheme or a URL without "://",
 * so both are rejected here first: the caller's one-line message is then the only output. */
static int provider_scheme_known(const char *provider)
{
    static const char *const schemes[] = {"udpm", "file", "tcpq", "mpudpm", "memq"};
    const char *sep = strstr(provider, "://");
    size_t i, n;
    if (sep == NULL) {
        return 0;
    }
    n = (size_t)(sep - provider);
    for (i = 0u; i < sizeof schemes / sizeof schemes[0]; ++i) {
        if (strlen(schemes[i]) == n && strncmp(provider, schemes[i], n) == 0) {
            return 1;
        }
    }
    return 0;
}

/* url_rest: the LCM provider URL, "" for LINK_DEFAULT_LCM_URL, optionally followed by
 * "#auth=KEYFILE" or "#auth_hmac=KEYFILE" (stripped here: liblcm sees only the provider and its
 * own ?options). */
static int open_link(link_t *self, const char *url_rest, char *err, size_t err_len)
{
    char prov[512];
    const char *sip = strstr(url_rest, "#auth=");
    const char *hmac = strstr(url_rest, "#auth_hmac=");
    const char *hash = sip != NULL ? sip : hmac;
    const char *keyfile = sip != NULL ? sip + strlen("#auth=")
                          : hmac != NULL ? hmac + strlen("#auth_hmac=") : NULL;
    const char *provider;
    const size_t plen = hash != NULL ? (size_t)(hash - url_rest) : strlen(url_rest);
    lcm_impl_t *im;
    if (plen >= sizeof prov) {
        (void)snprintf(err, err_len, "lcm: provider URL longer than %zu bytes", sizeof prov - 1u);
        return -1;
    }
    memcpy(prov, url_rest, plen);
    prov[plen] = '\0';
    provider = prov[0] != '\0' ? prov : LINK_DEFAULT_LCM_URL;
    if (!provider_scheme_known(provider)) {
        (void)snprintf(err, err_len,
                       "lcm: unknown provider in '%s' (want udpm://, mpudpm://, memq://, "
                       "tcpq:// or file:// after lcm://)",
                       provider);
        return -1;
    }
    im = calloc(1u, sizeof *im);
    if (im == NULL) {
        (void)snprintf(err, err_len, "lcm: out of memory");
        return -1;
    }
    im->lcm = lcm_create(provider);
    if (im->lcm == NULL) {
        if (strncmp(provider, "udpm://", 7u) == 0 && udpm_route_missing(provider)) {
            (void)snprintf(err, err_len,
                           "lcm: cannot open %s: no multicast route; add one with "
                           "`ip link set lo multicast on` and `ip route add 224.0.0.0/4 dev lo`",
                           provider);
        } else {
            (void)snprintf(err, err_len, "lcm: cannot open provider '%s' (lcm_create failed)", provider);
        }
        free(im);
        return -1;
    }
    im->owner = self;
    seq_guard_init(&im->guard, &lcm_seq_cfg);
    if (keyfile != NULL &&
        load_key(im, keyfile, sip != NULL ? mac_siphash : mac_hmac, err, err_len) != 0) {
        lcm_destroy(im->lcm);
        free(im);
        return -1;
    }
    e2e_tx_init(&im->tx[tx_cmd], tx_cmd);
    e2e_tx_init(&im->tx[tx_state], tx_state);
    e2e_tx_init(&im->tx[tx_status], tx_status);
    e2e_tx_init(&im->tx[tx_timing], tx_timing);
    /* two joints: joint_cmd_t / joint_state_t; another count: joint_cmd_n_t / joint_state_n_t */
    const int two = self->n_joints == (uint8_t)WIRE_N_JOINTS;
    if ((two ? layout_of_robot_joint_cmd_t(&im->lay[tx_cmd])
             : layout_of_robot_joint_cmd_n_t(&im->lay[tx_cmd])) != 0 ||
        (two ? layout_of_robot_joint_state_t(&im->lay[tx_state])
             : layout_of_robot_joint_state_n_t(&im->lay[tx_state])) != 0 ||
        layout_of_robot_status_t(&im->lay[tx_status]) != 0 ||
        layout_of_robot_timing_t(&im->lay[tx_timing]) != 0 ||
        (two ? state_content_robot_joint_state_t(im) : state_content_robot_joint_state_n_t(im)) != 0) {
        (void)snprintf(err, err_len, "lcm: a message type's encoding has no 4-byte crc field");
        lcm_destroy(im->lcm);
        free(im);
        return -1;
    }
    if (self->role == link_role_plant) {
        im->own_id = tx_state;
        im->own_seq = two ? seq_of_robot_joint_state_t : seq_of_robot_joint_state_n_t;
        (void)e2e_rx_init(&im->rx, tx_cmd, LCM_MAX_DELTA);
        im->sub = lcm_subscribe(im->lcm, LINK_CHANNEL_CMD, two ? on_cmd : on_cmd_n, im);
        im->own_sub = lcm_subscribe(im->lcm, LINK_CHANNEL_STATE,
                                    two ? on_own_state : on_own_state_n, im);
    } else {
        im->own_id = tx_cmd;
        im->own_seq = two ? seq_of_robot_joint_cmd_t : seq_of_robot_joint_cmd_n_t;
        (void)e2e_rx_init(&im->rx, tx_state, LCM_MAX_DELTA);
        im->sub = lcm_subscribe(im->lcm, LINK_CHANNEL_STATE, two ? on_state : on_state_n, im);
        im->own_sub = lcm_subscribe(im->lcm, LINK_CHANNEL_CMD, two ? on_own_cmd : on_own_cmd_n, im);
    }
    if (im->sub == NULL || im->own_sub == NULL) {
        (void)snprintf(err, err_len, "lcm: cannot subscribe on provider '%s'", provider);
        lcm_destroy(im->lcm);
        free(im);
        return -1;
    }
    self->impl = im;
    return 0;
}

static link_result_t published(link_t *self, int rc)
{
    if (rc != 0) {
        self->stats.send_errors++;
        return link_error;
    }
    self->stats.sent++;
    return link_ok;
}

/* Injection (link_inject.h): the encoded message is the unit, published raw on the channel of
 * the role's message (plant: states, controller: commands), so every kind acts on exactly the
 * bytes a receiver sees. */
static int emit_unit(void *ctx, const link_inject_unit_t *u)
{
    lcm_impl_t *im = ctx;
    uint32_t seq;
    const int size = (int)im->lay[im->own_id].size;
    /* what the injector sends (changed, delayed) is still this link's own message */
    if ((size_t)u->len >= (size_t)size && im->own_seq(u->data, size, &seq)) {
        remember_sent(im, seq, u->data);
    }
    const char *ch = im->owner->role == link_role_plant ? LINK_CHANNEL_STATE : LINK_CHANNEL_CMD;
    return lcm_publish(im->lcm, ch, u->data, u->len) == 0 ? 0 : -1;
}

/* n encoded bytes (n > 0, from encode_T; n < 0: nothing to send, a send error) on channel:
 * through the injector when there is one (only the role's own message kind goes through it),
 * else published as they are. */
static link_result_t publish_encoded(link_t *self, const char *channel, const uint8_t *enc, int n,
                                     int injectable)
{
    lcm_impl_t *im = self->impl;
    link_inject_unit_t u;
    int rc;
    if (n <= 0) {
        return published(self, -1);
    }
    if (!injectable || self->inject == NULL) {
        return published(self, lcm_publish(im->lcm, channel, enc, (unsigned)n));
    }
    if (n > (int)LINK_INJECT_MAX_UNIT) {
        return published(self, -1);
    }
    memset(&u, 0, sizeof u);
    memcpy(u.data, enc, (size_t)n);
    u.len = (uint16_t)n;
    link_inject_begin(self->inject, 1u);
    rc = link_inject_put(self->inject, &u, emit_unit, self->impl);
    rc |= link_inject_end(self->inject, emit_unit, self->impl);
    return published(self, rc);
}

/* The fields of a command / state into the LCM type of the link's count (the same field names
 * in the two-joint and the n-joint type): the first n joints, the rest stay 0. */
#define FILL_CMD(m, c, n)                                                                          \
    do {                                                                                           \
        unsigned j_;                                                                               \
        memset(&(m), 0, sizeof (m));                                                               \
        (m).seq = i32_of((c)->seq);                                                                \
        (m).t_send_ns = (int64_t)(c)->t_send_ns;                                                   \
        for (j_ = 0u; j_ < (n); j_++) {                                                            \
            (m).mode[j_] = (int8_t)(c)->mode[j_];                                                  \
            (m).u[j_] = (c)->u[j_];                                                                \
        }                                                                                          \
        (m).flags = (int8_t)(c)->flags;                                                            \
    } while (0)
#define FILL_STATE(m, s, n)                                                                        \
    do {                                                                                           \
        unsigned j_;                                                                               \
        memset(&(m), 0, sizeof (m));                                                               \
        (m).seq = i32_of((s)->seq);                                                                \
        (m).cmd_seq = i32_of((s)->cmd_seq);                                                        \
        (m).t_cmd_rx_ns = (int64_t)(s)->t_cmd_rx_ns;                                               \
        (m).t_send_ns = (int64_t)(s)->t_send_ns;                                                   \
        for (j_ = 0u; j_ < (n); j_++) {                                                            \
            (m).enc_gray[j_] = i16_of((s)->enc_gray[j_]);                                          \
            (m).enc_incr_counts[j_] = (s)->enc_incr_counts[j_];                                    \
        }                                                                                          \
        for (j_ = 0u; j_ < (unsigned)WIRE_N_JOINTS; j_++) {                                        \
            (m).wheel_counts[j_] = (s)->wheel_counts[j_];                                          \
            (m).force_raw[j_] = (s)->force_raw[j_];                                                \
        }                                                                                          \
        (m).status = i16_of((s)->status);                                                          \
    } while (0)

static link_result_t send_cmd(link_t *self, const wire_cmd_t *cmd)
{
    lcm_impl_t *im = self->impl;
    uint8_t enc[ENC_BUF_MAX];
    const unsigned nj = self->n_joints;
    int n;
    if (nj == (unsigned)WIRE_N_JOINTS) {
        robot_joint_cmd_t m;
        FILL_CMD(m, cmd, nj);
        n = encode_robot_joint_cmd_t(im, tx_cmd, &m, enc);
    } else {
        robot_joint_cmd_n_t m;
        FILL_CMD(m, cmd, nj);
        m.n_joints = (int8_t)nj;
        n = encode_robot_joint_cmd_n_t(im, tx_cmd, &m, enc);
    }
    if (n > 0) {
        remember_sent(im, cmd->seq, enc);
    }
    return publish_encoded(self, LINK_CHANNEL_CMD, enc, n, 1);
}

static link_result_t send_state(link_t *self, const wire_state_t *s)
{
    lcm_impl_t *im = self->impl;
    uint8_t enc[ENC_BUF_MAX];
    const unsigned nj = self->n_joints;
    int n;
    if (nj == (unsigned)WIRE_N_JOINTS) {
        robot_joint_state_t m;
        FILL_STATE(m, s, nj);
        n = encode_robot_joint_state_t(im, tx_state, &m, enc);
    } else {
        robot_joint_state_n_t m;
        FILL_STATE(m, s, nj);
        m.n_joints = (int8_t)nj;
        m.n_points = (int8_t)s->img.n_points; /* <= WIRE_MAX_POINTS: link_send_state */
        m.frame = i32_of(s->img.frame);
        for (unsigned p = 0u; p < s->img.n_points; ++p) {
            m.pt_status[p] = (int8_t)s->img.pt_status[p];
            m.img_xy[2u * p] = s->img.xy[p][0];
            m.img_xy[2u * p + 1u] = s->img.xy[p][1];
        }
        n = encode_robot_joint_state_n_t(im, tx_state, &m, enc);
    }
    if (n > 0) {
        remember_sent(im, s->seq, enc);
    }
    return publish_encoded(self, LINK_CHANNEL_STATE, enc, n, 1);
}

static int flush_inject(link_t *self)
{
    return link_inject_flush(self->inject, emit_unit, self->impl);
}

static link_result_t send_status(link_t *self, const wire_status_t *s)
{
    lcm_impl_t *im = self->impl;
    robot_status_t m;
    uint8_t enc[ENC_BUF_MAX];
    memset(&m, 0, sizeof m);
    m.seq = i32_of(s->seq);
    m.t_send_ns = (int64_t)s->t_send_ns;
    m.mode = (int8_t)s->mode;
    m.fault_bits = i32_of(s->fault_bits);
    m.rx_count = i32_of(s->rx_count);
    m.rx_errors = i32_of(s->rx_errors);
    m.deadline_misses = i32_of(s->deadline_misses);
    return publish_encoded(self, LINK_CHANNEL_STATUS, enc,
                           encode_robot_status_t(im, tx_status, &m, enc), 0);
}

static link_result_t send_timing(link_t *self, const wire_timing_t *t)
{
    lcm_impl_t *im = self->impl;
    robot_timing_t m;
    uint8_t enc[ENC_BUF_MAX];
    memset(&m, 0, sizeof m);
    m.seq = i32_of(t->seq);
    m.cmd_seq = i32_of(t->cmd_seq);
    m.t_wake_ns = (int64_t)t->t_wake_ns;
    m.wake_latency_ns = i32_of(t->wake_latency_ns);
    m.compute_ns = i32_of(t->compute_ns);
    m.rtt_ns = i32_of(t->rtt_ns);
    return publish_encoded(self, LINK_CHANNEL_TIMING, enc,
                           encode_robot_timing_t(im, tx_timing, &m, enc), 0);
}

/* Handle LCM traffic until a usable message arrived or the timeout expired. */
static link_result_t wait_usable(link_t *self, int64_t timeout_us, link_rx_info_t *info)
{
    lcm_impl_t *im = self->impl;
    uint64_t deadline = timeout_us >= 0 ? link_now_ns() + (uint64_t)timeout_us * 1000u : 0u;
    int fd = lcm_get_fileno(im->lcm);
    while (!im->have) {
        struct pollfd pfd;
        int wait_ms = -1, rc;
        if (timeout_us >= 0) {
            uint64_t now = link_now_ns();
            if (now >= deadline) {
                wait_ms = 0;
            } else {
                /* round up, so a short wait still blocks instead of spinning */
                wait_ms = (int)((deadline - now + 999999u) / 1000000u);
            }
        }
        pfd.fd = fd;
        pfd.events = POLLIN;
        pfd.revents = 0;
        rc = poll(&pfd, 1, wait_ms);
        if (rc < 0) {
            if (errno == EINTR) {
                continue;
            }
            return link_error;
        }
        if (rc == 0) {
            if (timeout_us >= 0 && link_now_ns() >= deadline) {
                return link_timeout;
            }
            continue;
        }
        if (lcm_handle(im->lcm) != 0) {
            return link_error;
        }
    }
    im->have = 0;
    info->rx_ns = im->rx_ns;
    info->e2e = im->st;
    info->rejected = im->rejected_since;
    im->rejected_since = 0u;
    self->stats.received++;
    return link_ok;
}

static link_result_t recv_cmd(link_t *self, wire_cmd_t *msg, int64_t timeout_us, link_rx_info_t *info)
{
    lcm_impl_t *im = self->impl;
    link_result_t r = wait_usable(self, timeout_us, info);
    if (r == link_ok) {
        *msg = im->cmd;
    }
    return r;
}

static link_result_t recv_state(link_t *self, wire_state_t *msg, int64_t timeout_us, link_rx_info_t *info)
{
    lcm_impl_t *im = self->impl;
    link_result_t r = wait_usable(self, timeout_us, info);
    if (r == link_ok) {
        *msg = im->state;
    }
    return r;
}

static void close_link(link_t *self)
{
    lcm_impl_t *im = self->impl;
    if (im == NULL) {
        return;
    }
    (void)lcm_unsubscribe(im->lcm, im->sub);
    if (im->own_sub != NULL) {
        (void)lcm_unsubscribe(im->lcm, im->own_sub);
    }
    lcm_destroy(im->lcm);
    sodium_memzero(im->key, sizeof im->key);
    sodium_memzero(im->sip_key, sizeof im->sip_key);
    free(im);
}

const link_ops_t link_ops_lcm = {
    .scheme = "lcm://",
    .url_arg = "PROVIDER",
    .transport = "lcm",
    .seq_from_sender = 1,
    .unit_is_frame = 0,
    .images = 1,
    .open = open_link,
    .send_cmd = send_cmd,
    .send_state = send_state,
    .send_status = send_status,
    .send_timing = send_timing,
    .recv_cmd = recv_cmd,
    .recv_state = recv_state,
    .flush_inject = flush_inject,
    .close = close_link,
};
#else
/* ISO C forbids an empty translation unit. */
typedef int link_lcm_disabled_t;
#endif

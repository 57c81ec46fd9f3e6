/*
 * tests/fuzz/fuzz_lcm_handlers.c - libFuzzer target: received LCM bytes -> the lcm-gen _decode
 * functions of msgs/lcm/ (every .lcm type) and the link layer's receive path (msgs/link/link.h over LCM).
 *
 * White-box (docs/conventions.md, "Build layout"): the message handlers of the LCM backend
 * (on_cmd, on_state) are static in msgs/link/link_lcm.c, and the lcm_t a link publishes on is internal, so this file #includes
 * link_lcm.c. The link is opened on LCM's in-process provider memq://, so the bytes travel the
 * real path: lcm_publish -> lcm_handle -> on_cmd/on_state (the raw received bytes: length,
 * decode, CRC-32 over them, E2E check) -> link_recv_cmd/link_recv_state. Only the lcm_impl_t
 * fields `lcm` and `rx` of link_lcm.c are used.
 *
 * Input: [role u8] (bit 0: 1 plant, receives ROBOT_CMD; 0 controller, receives ROBOT_STATE), then
 * chunks until the input ends: [channel u8][len u8][len bytes] with channel % 5 selecting
 * ROBOT_CMD, ROBOT_STATE, ROBOT_STATUS, ROBOT_TIMING or ROBOT_OTHER. A new link per input.
 *
 * Invariants (abort on violation; leaks are found by LeakSanitizer at exit of each input's link):
 *   - each of the four _decode functions, on an exact-length heap copy of the chunk: fails iff
 *     the chunk is shorter than the type's fixed encoded size or does not start with the type's
 *     fingerprint; on success it consumed exactly encoded_size bytes and re-encoding gives the
 *     same bytes (so nothing is lost or invented; NaN payloads included);
 *   - after each chunk, one link_recv with timeout 0 returns link_ok iff the chunk was on the
 *     role's channel, decodes with exactly its length, and a shadow E2E receiver fed the
 *     bit-wise CRC-32 verdict (tests/common/crc32_ref.h, over the received bytes with the 4 crc
 *     bytes zeroed) classifies it usable; otherwise link_timeout. A chunk on the role's channel with the
 *     type's fingerprint and another length counts wrong_length, one without it undecodable
 *     (neither reaches E2E); nothing is ever printed (stdout and stderr point at a file that
 *     must stay empty); On link_ok every field equals the decoded message (bit casts of
 *     the uint32 fields), info.e2e is the shadow's status and info.rejected the number of chunks
 *     dropped since the previous ok;
 *   - link stats: received, rejected, undecodable, wrong_length and the per-status counts equal
 *     the shadow's; the other
 *     role's receive call returns link_error.
 */
#include "msgs/link/link_lcm.c"

#include "tests/common/crc32_ref.h"
#include "tests/fuzz/fuzz_common.h"

static int starts_with_hash(const uint8_t *d, size_t n, int64_t hash)
{
    const uint64_t h = (uint64_t)hash;
    int i;
    if (n < 8u) {
        return 0;
    }
    for (i = 0; i < 8; i++) {
        if (d[i] != (uint8_t)(h >> (56 - 8 * i))) {
            return 0;
        }
    }
    return 1;
}

/* Decode T from d[0..n), check the documented decoder contract, return 1 if it decoded. */
#define DEFINE_TRIP(T)                                                                          \
    static int trip_##T(const uint8_t *d, size_t n, T *m)                                       \
    {                                                                                           \
        T z;                                                                                    \
        uint8_t re[ENC_BUF_MAX];                                                                \
        int size, got;                                                                          \
        memset(&z, 0, sizeof z);                                                                \
        size = T##_encoded_size(&z);                                                            \
        FUZZ_CHECK(size > 8 && size <= ENC_BUF_MAX, #T ": fixed encoded size");                 \
        got = T##_decode(d, 0, (int)n, m);                                                      \
        if (n < (size_t)size || !starts_with_hash(d, n, __##T##_get_hash())) {                  \
            FUZZ_CHECK(got < 0, #T ": short input or wrong fingerprint is rejected");           \
            return 0;                                                                           \
        }                                                                                       \
        FUZZ_CHECK(got == size, #T ": decode consumes exactly the encoded size");               \
        FUZZ_CHECK(T##_encode(re, 0, size, m) == size, #T ": re-encode");                       \
        FUZZ_CHECK(memcmp(re, d, (size_t)size) == 0, #T ": decode/encode round trip exact");    \
        (void)T##_decode_cleanup(m);                                                            \
        return 1;                                                                               \
    }
DEFINE_TRIP(robot_joint_cmd_t)
DEFINE_TRIP(robot_joint_state_t)
DEFINE_TRIP(robot_status_t)
DEFINE_TRIP(robot_timing_t)

static const char *const channels[5] = {LINK_CHANNEL_CMD, LINK_CHANNEL_STATE, LINK_CHANNEL_STATUS,
                                        LINK_CHANNEL_TIMING, "ROBOT_OTHER"};

/* stdout and stderr point at this file while the link handles a message, and it must stay
 * empty (glibc's stdout and stderr are assignable FILE *s; sanitizer reports write to fd 2
 * directly and are not affected). */
static FILE *sink;

typedef struct {
    int plant;
    e2e_rx_t shadow;
    uint32_t ok, rejected, rejected_since, undecodable, wrong_length;
    /* the freshness window on seq (msgs/seq_guard.h, as the link configures it: a value 1..1000
     * ahead of the last adopted one, or equal, goes on to the counter; anything else is
     * wrong_sequence and leaves the counter alone). A restart run is adopted only after 100 ms
     * without an adopted value: one input runs far shorter, so the model never resyncs. */
    int have_seq;
    uint32_t last_seq;
    uint32_t stale_seq;
} model_t;

#define MODEL_SEQ_WINDOW 1000u

/* The window's verdict on seq: 1 passes on to the counter (adopting a newer value), 0 stale. */
static int model_seq_passes(model_t *md, uint32_t seq)
{
    const uint32_t delta = seq - md->last_seq;
    if (!md->have_seq || (delta >= 1u && delta <= MODEL_SEQ_WINDOW)) {
        md->have_seq = 1;
        md->last_seq = seq;
        return 1;
    }
    return delta == 0u;
}

static void check_cmd(const wire_cmd_t *w, const robot_joint_cmd_t *m)
{
    unsigned j;
    FUZZ_CHECK(w->seq == (uint32_t)m->seq && w->t_send_ns == (uint64_t)m->t_send_ns, "cmd seq/time");
    for (j = 0u; j < 2u; j++) {
        FUZZ_CHECK(w->mode[j] == (uint8_t)m->mode[j], "cmd mode");
        FUZZ_CHECK(memcmp(&w->u[j], &m->u[j], sizeof w->u[j]) == 0, "cmd u bits");
    }
    FUZZ_CHECK(w->flags == (uint8_t)m->flags, "cmd flags");
}

static void check_state(const wire_state_t *w, const robot_joint_state_t *m)
{
    unsigned j;
    FUZZ_CHECK(w->seq == (uint32_t)m->seq && w->cmd_seq == (uint32_t)m->cmd_seq, "state seqs");
    FUZZ_CHECK(w->t_cmd_rx_ns == (uint64_t)m->t_cmd_rx_ns && w->t_send_ns == (uint64_t)m->t_send_ns,
               "state times");
    for (j = 0u; j < 2u; j++) {
        FUZZ_CHECK(w->enc_gray[j] == (uint16_t)m->enc_gray[j], "state gray");
        FUZZ_CHECK(w->enc_incr_counts[j] == m->enc_incr_counts[j], "state incr");
        FUZZ_CHECK(w->wheel_counts[j] == m->wheel_counts[j], "state wheel");
        FUZZ_CHECK(w->force_raw[j] == m->force_raw[j], "state force");
    }
    FUZZ_CHECK(w->status == (uint16_t)m->status, "state status");
}

static void one_chunk(link_t *link, model_t *md, unsigned chan, const uint8_t *d, size_t n)
{
    lcm_impl_t *im = link->impl;
    robot_joint_cmd_t mc;
    robot_joint_state_t ms;
    robot_status_t mst;
    robot_timing_t mt;
    const int is_cmd = trip_robot_joint_cmd_t(d, n, &mc);
    const int is_state = trip_robot_joint_state_t(d, n, &ms);
    const int our_chan = md->plant ? chan == 0u : chan == 1u;
    const int decodes = md->plant ? is_cmd : is_state;
    int want_ok = 0;
    e2e_status_t want = e2e_status_wrong_crc;
    link_rx_info_t info;
    link_result_t r;
    wire_cmd_t wc;
    wire_state_t ws;
    FILE *saved_err, *saved_out;
    robot_joint_cmd_t zc;
    robot_joint_state_t zs;

    (void)trip_robot_status_t(d, n, &mst);
    (void)trip_robot_timing_t(d, n, &mt);
    FUZZ_CHECK(!(is_cmd && is_state), "fingerprints tell the types apart");
    memset(&zc, 0, sizeof zc);
    memset(&zs, 0, sizeof zs);

    const int64_t our_hash =
        md->plant ? __robot_joint_cmd_t_get_hash() : __robot_joint_state_t_get_hash();
    const size_t our_size = (size_t)(md->plant ? robot_joint_cmd_t_encoded_size(&zc)
                                               : robot_joint_state_t_encoded_size(&zs));
    if (!md->plant && chan == 0u) {
        /* the controller decodes its own command channel too (the second-master check):
         * a decode error is counted the same way (a valid foreign command: foreign_cmds) */
        const size_t cmd_size = (size_t)robot_joint_cmd_t_encoded_size(&zc);
        if (!starts_with_hash(d, n, __robot_joint_cmd_t_get_hash())) {
            md->undecodable++;
        } else if (!is_cmd || n != cmd_size) {
            md->wrong_length++;
        }
    }
    if (md->plant && chan == 1u) {
        /* the simulator decodes its own state channel too (the echo check for a second plant):
         * a decode error is counted the same way (a valid foreign state: foreign_states) */
        const size_t state_size = (size_t)robot_joint_state_t_encoded_size(&zs);
        if (!starts_with_hash(d, n, __robot_joint_state_t_get_hash())) {
            md->undecodable++;
        } else if (!is_state || n != state_size) {
            md->wrong_length++;
        }
    }
    if (our_chan && !starts_with_hash(d, n, our_hash)) {
        md->undecodable++;
    } else if (our_chan && (!decodes || n != our_size)) {
        md->wrong_length++;
    } else if (our_chan) {
        const size_t size = our_size;
        const uint32_t crc_rx = md->plant ? (uint32_t)mc.crc : (uint32_t)ms.crc;
        const int8_t counter = md->plant ? mc.e2e_counter : ms.e2e_counter;
        const int crc_ok = crc32_ref(d, size, size - 4u) == crc_rx;
        const uint32_t seq = md->plant ? (uint32_t)mc.seq : (uint32_t)ms.seq;
        if (crc_ok && !model_seq_passes(md, seq)) {
            want = e2e_status_wrong_sequence;
            md->shadow.count[want]++;
            md->stale_seq++;
        } else {
            want = e2e_rx_update(&md->shadow, crc_ok, (uint8_t)counter);
        }
        want_ok = e2e_status_usable(want);
        if (!want_ok) {
            md->rejected++;
            md->rejected_since++;
        }
    }

    FUZZ_CHECK(lcm_publish(im->lcm, channels[chan], d, (unsigned)n) == 0, "memq publish");
    saved_err = stderr;
    saved_out = stdout;
    stderr = sink;
    stdout = sink;
    r = md->plant ? link_recv_cmd(link, &wc, 0, &info) : link_recv_state(link, &ws, 0, &info);
    stderr = saved_err;
    stdout = saved_out;
    FUZZ_CHECK(fflush(sink) == 0 && ftell(sink) == 0L, "nothing printed while receiving");

    if (want_ok) {
        FUZZ_CHECK(r == link_ok, "usable message on our channel is received");
        FUZZ_CHECK(info.e2e == want, "info.e2e is the shadow's status");
        FUZZ_CHECK(info.rejected == md->rejected_since, "info.rejected counts drops since last ok");
        if (md->plant) {
            check_cmd(&wc, &mc);
        } else {
            check_state(&ws, &ms);
        }
        md->ok++;
        md->rejected_since = 0u;
    } else {
        FUZZ_CHECK(r == link_timeout, "anything else: nothing received, timeout");
    }
    {
        const link_stats_t *st = link_get_stats(link);
        unsigned k;
        FUZZ_CHECK(st->received == md->ok && st->rejected == md->rejected, "stats received/rejected");
        FUZZ_CHECK(st->undecodable == md->undecodable && st->wrong_length == md->wrong_length,
                   "stats undecodable/wrong_length");
        FUZZ_CHECK(st->stale_seq == md->stale_seq, "stats stale_seq (the seq window)");
        for (k = 0u; k < (unsigned)E2E_STATUS_COUNT; k++) {
            FUZZ_CHECK(st->e2e[k] == md->shadow.count[k], "stats per E2E status");
        }
    }
}

int LLVMFuzzerTestOneInput(const uint8_t *data, size_t size)
{
    fuzz_in_t in;
    link_t link;
    model_t md;
    char err[256];
    FUZZ_SELFTEST(data, size);
    if (sink == NULL) {
        sink = tmpfile();
        FUZZ_CHECK(sink != NULL, "open a temporary file");
    }
    in.p = data;
    in.n = size;
    memset(&md, 0, sizeof md);
    md.plant = (fuzz_u8(&in) & 1u) != 0u;
    FUZZ_CHECK(link_open(&link, "lcm://memq://", md.plant ? link_role_plant : link_role_controller,
                         err, sizeof err) == 0,
               "memq link opens");
    {
        const lcm_impl_t *im = link.impl;
        FUZZ_CHECK(e2e_rx_init(&md.shadow, im->rx.data_id, im->rx.max_delta_counter) == 0,
                   "shadow receiver with the link's max delta");
    }
    {
        wire_cmd_t wc;
        wire_state_t ws;
        const link_result_t wrong = md.plant ? link_recv_state(&link, &ws, 0, NULL)
                                             : link_recv_cmd(&link, &wc, 0, NULL);
        FUZZ_CHECK(wrong == link_error, "the other role's receive is an error");
    }
    while (in.n > 0u) {
        const unsigned chan = fuzz_u8(&in) % 5u;
        size_t n = fuzz_u8(&in);
        uint8_t *buf;
        n = n < in.n ? n : in.n;
        buf = malloc(n > 0u ? n : 1u); /* exact length: an over-read is an ASan report */
        FUZZ_CHECK(buf != NULL, "malloc");
        memcpy(buf, in.p, n);
        in.p += n;
        in.n -= n;
        one_chunk(&link, &md, chan, buf, n);
        free(buf);
    }
    link_close(&link);
    return 0;
}

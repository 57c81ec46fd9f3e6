/*
 * tests/msgs/test_link_lcm_auth.c - the LCM link's authentication (msgs/link/link_lcm.c,
 * docs/wire.md "Authentication") on the bytes as they are sent and as they arrive, over memq://
 * (in process, no network).
 *
 * White-box (docs/conventions.md, "Build layout"): the lcm_t a link publishes on is internal, so
 * this file #includes link_lcm.c (only the lcm_impl_t fields lcm and lay are read).
 *
 * Every check is exact (bytes and counts). The reference tags are computed here from their
 * definitions with libsodium itself, not with the link's functions: #auth= is SipHash-2-4
 * (crypto_shorthash) under the 16-byte key crypto_generichash(label, file key) over the whole
 * encoding, 8 bytes; #auth_hmac= is crypto_auth truncated to 16 bytes. The CRC reference is the
 * bit-wise definition (tests/common/crc32_ref.h).
 */
#include <stdarg.h>
#include <stddef.h>
#include <setjmp.h>
#include <stdint.h>
#include <sys/stat.h>
#include <cmocka.h>

#include "msgs/link/link_lcm.c"
#include "tests/common/crc32_ref.h"
#include "tests/common/lcm_capture.h"

#define SIP_LABEL "robot-bench lcm siphash24 key" /* docs/wire.md: the derivation's label */

typedef struct {
    char path[64];
    unsigned char key[32];
} keyfile_t;

/* A key file of 64 hex digits and a newline at mode `mode`; the key is i * 7 + seed. */
static void keyfile_make(keyfile_t *k, unsigned seed, mode_t mode)
{
    char hex[65];
    int fd;
    for (unsigned i = 0u; i < 32u; i++) {
        k->key[i] = (unsigned char)(i * 7u + seed);
    }
    (void)sodium_bin2hex(hex, sizeof hex, k->key, sizeof k->key);
    (void)snprintf(k->path, sizeof k->path, "/tmp/test_link_lcm_auth.XXXXXX");
    fd = mkstemp(k->path);
    assert_true(fd >= 0);
    assert_int_equal(write(fd, hex, 64u), 64);
    assert_int_equal(write(fd, "\n", 1u), 1);
    assert_int_equal(fchmod(fd, mode), 0);
    assert_int_equal(close(fd), 0);
}

/* The reference tag of the n bytes at d under k (#auth=, 8 bytes; hmac: #auth_hmac=, 16). */
static size_t ref_tag(const keyfile_t *k, int hmac, const uint8_t *d, size_t n, uint8_t *tag)
{
    unsigned char sip[crypto_shorthash_KEYBYTES], full[crypto_auth_BYTES];
    if (hmac) {
        assert_int_equal(crypto_auth(full, d, n, k->key), 0);
        memcpy(tag, full, 16u);
        return 16u;
    }
    assert_int_equal(crypto_generichash(sip, sizeof sip, (const unsigned char *)SIP_LABEL,
                                        strlen(SIP_LABEL), k->key, sizeof k->key), 0);
    assert_int_equal(crypto_shorthash(tag, d, n, sip), 0);
    return 8u;
}

/* A command seq / counter with its reference CRC and, unless k is NULL, its reference tag
 * appended. Returns the length. */
static size_t make_cmd(uint8_t *buf, uint32_t seq, int8_t counter, const keyfile_t *k, int hmac)
{
    robot_joint_cmd_t m;
    int n;
    memset(&m, 0, sizeof m);
    m.seq = (int32_t)seq;
    m.t_send_ns = 1000;
    m.mode[0] = 1;
    m.u[0] = 2.5f;
    m.e2e_counter = counter;
    n = robot_joint_cmd_t_encode(buf, 0, ENC_BUF_MAX, &m);
    assert_true(n > 8);
    m.crc = (int32_t)crc32_ref(buf, (size_t)n, (size_t)n - 4u);
    assert_int_equal(robot_joint_cmd_t_encode(buf, 0, ENC_BUF_MAX, &m), n);
    return (size_t)n + (k != NULL ? ref_tag(k, hmac, buf, (size_t)n, buf + n) : 0u);
}

/* The sent bytes are the encoding (its reference CRC) and then the reference tag of the
 * encoding: 8 bytes of SipHash-2-4 for #auth=, 16 of crypto_auth for #auth_hmac=, for 5
 * consecutive commands of each (the tag covers the seq and counter, which change each time). */
static void test_sent_tag_is_the_reference(void **state)
{
    static const char *const frag[2] = {"#auth=", "#auth_hmac="};
    keyfile_t k;
    (void)state;
    keyfile_make(&k, 3u, 0600);
    for (int hmac = 0; hmac < 2; hmac++) {
        link_t l;
        char url[128], err[256];
        capture_t cap;
        memset(&cap, 0, sizeof cap);
        (void)snprintf(url, sizeof url, "lcm://memq://%s%s", frag[hmac], k.path);
        assert_int_equal(link_open(&l, url, link_role_controller, err, sizeof err), 0);
        lcm_impl_t *im = l.impl;
        const size_t size = im->lay[tx_cmd].size;
        lcm_subscription_t *sub = lcm_subscribe(im->lcm, LINK_CHANNEL_CMD, on_capture, &cap);
        assert_non_null(sub);
        for (uint32_t i = 0u; i < 5u; i++) {
            wire_cmd_t w;
            uint8_t tag[16];
            memset(&w, 0, sizeof w);
            w.n_joints = WIRE_N_JOINTS; /* the link's count (link_open: 2) */
            w.seq = 100u + i;
            w.u[0] = (float)i;
            assert_int_equal(link_send_cmd(&l, &w), link_ok);
            assert_int_equal(lcm_handle(im->lcm), 0);
            assert_int_equal(cap.count, i + 1u);
            const size_t tl = ref_tag(&k, hmac, cap.data, size, tag);
            assert_int_equal(cap.n, size + tl);
            assert_memory_equal(&cap.data[size], tag, tl);
            assert_true(crc32_ref(cap.data, size, size - 4u) ==
                        ((uint32_t)cap.data[size - 4u] << 24 | (uint32_t)cap.data[size - 3u] << 16 |
                         (uint32_t)cap.data[size - 2u] << 8 | (uint32_t)cap.data[size - 1u]));
        }
        (void)lcm_unsubscribe(im->lcm, sub);
        link_close(&l);
    }
    (void)unlink(k.path);
}

static link_result_t offer(link_t *l, const uint8_t *d, size_t n, wire_cmd_t *got)
{
    lcm_impl_t *im = l->impl;
    link_rx_info_t info;
    assert_int_equal(lcm_publish(im->lcm, LINK_CHANNEL_CMD, d, (unsigned)n), 0);
    return link_recv_cmd(l, got, 0, &info);
}

/* A plant with #auth=: a flipped tag bit, a tag under another key, no tag, a genuine tag moved
 * onto another message, and the earlier kind's 16-byte tag are each refused and counted
 * (bad_mac 1..4; the 16-byte one is a wrong length for this kind) and never delivered; a replay
 * of a delivered message (its genuine tag) is refused on its old seq (stale_seq 1, no bad_mac);
 * the genuine messages around them are delivered, the last as E2E ok (no counter state moved). */
static void test_bad_tags_and_replay_refused(void **state)
{
    keyfile_t k, other;
    link_t l;
    char url[128], err[256];
    uint8_t ok0[ENC_BUF_MAX], ok1[ENC_BUF_MAX], ok2[ENC_BUF_MAX], b[ENC_BUF_MAX];
    wire_cmd_t got;
    (void)state;
    keyfile_make(&k, 5u, 0600);
    keyfile_make(&other, 9u, 0600);
    (void)snprintf(url, sizeof url, "lcm://memq://#auth=%s", k.path);
    assert_int_equal(link_open(&l, url, link_role_plant, err, sizeof err), 0);
    const size_t n0 = make_cmd(ok0, 41u, 0, &k, 0);
    const size_t n1 = make_cmd(ok1, 42u, 1, &k, 0);
    const size_t n2 = make_cmd(ok2, 43u, 2, &k, 0);
    const link_stats_t *st = link_get_stats(&l);

    assert_int_equal(offer(&l, ok0, n0, &got), link_ok);
    memcpy(b, ok1, n1);
    b[n1 - 1u] ^= 0x80u; /* one tag bit */
    assert_int_equal(offer(&l, b, n1, &got), link_timeout);
    assert_int_equal(st->bad_mac, 1u);
    assert_int_equal(offer(&l, b, make_cmd(b, 42u, 1, &other, 0), &got), link_timeout);
    assert_int_equal(st->bad_mac, 2u);
    assert_int_equal(offer(&l, ok1, n1 - 8u, &got), link_timeout); /* no tag */
    assert_int_equal(st->bad_mac, 3u);
    memcpy(b, ok1, n1 - 8u);
    memcpy(&b[n1 - 8u], &ok2[n2 - 8u], 8u); /* seq 43's genuine tag on seq 42 */
    assert_int_equal(offer(&l, b, n1, &got), link_timeout);
    assert_int_equal(st->bad_mac, 4u);
    assert_int_equal(offer(&l, b, make_cmd(b, 42u, 1, &k, 1), &got), link_timeout); /* 16 bytes */
    assert_int_equal(st->bad_mac, 4u);
    assert_int_equal(st->wrong_length, 1u);
    assert_int_equal(offer(&l, ok1, n1, &got), link_ok);
    assert_int_equal(got.seq, 42u);
    assert_int_equal(offer(&l, ok0, n0, &got), link_timeout); /* the replay of seq 41 */
    assert_int_equal(st->stale_seq, 1u);
    assert_int_equal(st->bad_mac, 4u);
    assert_int_equal(offer(&l, ok2, n2, &got), link_ok);
    assert_int_equal(got.seq, 43u);
    assert_int_equal(st->e2e[e2e_status_ok], 2u);
    assert_int_equal(st->received, 3u);
    link_close(&l);
    (void)unlink(k.path);
    (void)unlink(other.path);
}

/* The key file: readable by the group (0640) or others (0604) refused at open with one line
 * naming the mode and the fix; 0600 opens; a file that is not 64 hex digits is refused. */
static void test_key_file_checks(void **state)
{
    static const mode_t bad[2] = {0640, 0604};
    keyfile_t k;
    link_t l;
    char url[128], err[256], want[160];
    (void)state;
    for (int i = 0; i < 2; i++) {
        keyfile_make(&k, 1u, bad[i]);
        (void)snprintf(url, sizeof url, "lcm://memq://#auth=%s", k.path);
        assert_int_equal(link_open(&l, url, link_role_plant, err, sizeof err), -1);
        (void)snprintf(want, sizeof want, "mode %03o, must be 0600 (chmod 600 %s)", (unsigned)bad[i],
                       k.path);
        assert_non_null(strstr(err, want));
        assert_null(strchr(err, '\n'));
        assert_int_equal(chmod(k.path, 0600), 0);
        assert_int_equal(link_open(&l, url, link_role_plant, err, sizeof err), 0);
        link_close(&l);
        (void)unlink(k.path);
    }
    keyfile_make(&k, 1u, 0600);
    assert_int_equal(truncate(k.path, 40), 0);
    (void)snprintf(url, sizeof url, "lcm://memq://#auth=%s", k.path);
    assert_int_equal(link_open(&l, url, link_role_plant, err, sizeof err), -1);
    assert_non_null(strstr(err, "want 64 hex digits or 32 bytes"));
    (void)unlink(k.path);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_sent_tag_is_the_reference),
        cmocka_unit_test(test_bad_tags_and_replay_refused),
        cmocka_unit_test(test_key_file_checks),
    };
    if (sodium_init() < 0) {
        return 1;
    }
    return cmocka_run_group_tests(tests, NULL, NULL);
}

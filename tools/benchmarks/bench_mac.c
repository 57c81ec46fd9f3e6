/*
 * tools/benchmarks/bench_mac.c - cost per message of the LCM link's authentication
 * (msgs/link/link_lcm.c, #auth=): crypto_auth (HMAC-SHA-512-256) over one encoded message of
 * each size the link sends and receives, truncated to 16 bytes and compared in constant time,
 * as the sender (MAC) and the receiver (MAC + compare) do. A timing loop: prints ns per message,
 * asserts nothing (not a test). Build: gcc -O2 tools/benchmarks/bench_mac.c -lsodium.
 *   bench_mac [N]   N messages per size (default 200000)
 */
#include <sodium.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

static double now_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec * 1e9 + (double)ts.tv_nsec;
}

int main(int argc, char **argv)
{
    /* encoded sizes of robot_joint_cmd_t and robot_joint_state_t (8-byte fingerprint + fields);
     * the first pass is a warm-up (caches, frequency) and is not printed */
    static const size_t sizes[] = {36u, 63u};
    const long n = argc > 1 ? atol(argv[1]) : 200000L;
    unsigned char key[crypto_auth_KEYBYTES], msg[128], mac[crypto_auth_BYTES], rx[16];
    volatile int sink = 0;
    if (sodium_init() < 0 || n <= 0) {
        fputs("bench_mac: libsodium cannot start, or N <= 0\n", stderr);
        return 1;
    }
    randombytes_buf(key, sizeof key);
    randombytes_buf(msg, sizeof msg);
    memset(rx, 0, sizeof rx);
    for (long i = 0; i < n; i++) {
        crypto_auth(mac, msg, sizes[0], key);
    }
    for (size_t s = 0; s < sizeof sizes / sizeof sizes[0]; s++) {
        const double t0 = now_ns();
        for (long i = 0; i < n; i++) {
            msg[0] = (unsigned char)i;
            crypto_auth(mac, msg, sizes[s], key);
            sink += sodium_memcmp(mac, rx, 16u);
        }
        printf("bench_mac: %zu-byte message: %.0f ns per MAC + compare (%ld messages)\n", sizes[s],
               (now_ns() - t0) / (double)n, n);
    }
    return sink == 12345 ? 2 : 0;
}

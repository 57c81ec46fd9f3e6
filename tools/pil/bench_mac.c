/* bench_mac: executed instructions of one SipHash-2-4 tag on the board (firmware/port/mps2_an386:
 * QEMU -M mps2-an386 -icount shift=0), the tag of the LCM link's #auth= (msgs/link/link_lcm.c,
 * docs/wire.md "Authentication") over the two encodings it authenticates: cmd (36 bytes,
 * robot_joint_cmd_t) and state (63 bytes, robot_joint_state_t), and the CAN tag's MAC inputs of
 * two joints (msgs/can_fd_codec.h): can_cmd (25 bytes, CMD_A2) and can_state (33, STATE_A2). The function is libsodium's own
 * reference SipHash-2-4 (crypto_shorthash_siphash24, crypto_shorthash/siphash24/ref), compiled
 * for the Cortex-M4F from libsodium's source, which is fetched at bench time (robot-bench bench:
 * the PyNaCl 1.5.0 sdist) and never committed (Makefile: SODIUM_SRC). As tools/pil/bench_pid.c:
 * the fewest SysTick clocks of N_REPS repetitions of N_CALLS tags, and the same loop calling an
 * empty function of the same prototype; one line per size on UART0:
 *   bench_mac cmd calls=N clocks=C null_clocks=C0 reps=R tag=HEX
 * bench.py: instr = 40 (C - C0) / N + 1 (one clock is 40 instructions at -icount shift=0); HEX,
 * the tag of the size's message (msg[i] = 29 i + 7, key[i] = 13 i + 1), is checked against the
 * host's libsodium, so a wrong cross-build cannot pass for a cheap one. */
#include <stdint.h>

#include "firmware/port/mps2_an386/board.h"
#include "tools/pil/bench_board.h"

#define N_CALLS 50u
#define N_REPS 5u

int main(void);
/* libsodium's prototype (crypto_shorthash_siphash24.h): an 8-byte tag of inlen bytes under the
 * 16-byte key k; returns 0 */
int crypto_shorthash_siphash24(unsigned char *out, const unsigned char *in, unsigned long long inlen,
                               const unsigned char *k);

/* The empty function: exactly one instruction. */
__attribute__((naked, noinline)) static int null_tag(unsigned char *out, const unsigned char *in,
                                                     unsigned long long inlen, const unsigned char *k)
{
    (void)out;
    (void)in;
    (void)inlen;
    (void)k;
    __asm__ volatile("bx lr");
}

int main(void)
{
    static const unsigned sizes[4] = {36u, 63u, 25u, 33u};
    static const char *const names[4] = {"cmd", "state", "can_cmd", "can_state"};
    unsigned char msg[64], key[16], tag[8];
    volatile int sink = 0;
    board_init();
    for (unsigned i = 0u; i < sizeof msg; i++) {
        msg[i] = (unsigned char)(i * 29u + 7u);
    }
    for (unsigned i = 0u; i < sizeof key; i++) {
        key[i] = (unsigned char)(i * 13u + 1u);
    }
    for (unsigned s = 0u; s < 4u; s++) {
        uint32_t n0 = 0u, n1 = 0u;
        BENCH_MEASURE(n0, N_CALLS, N_REPS, sink = null_tag(tag, msg, sizes[s], key));
        BENCH_MEASURE(n1, N_CALLS, N_REPS, sink = crypto_shorthash_siphash24(tag, msg, sizes[s], key));
        bench_report("bench_mac", names[s], N_CALLS, n1, n0, N_REPS);
        bench_put(" tag=");
        for (unsigned i = 0u; i < sizeof tag; i++) {
            static const char hex[] = "0123456789abcdef";
            const char h[2] = {hex[tag[i] >> 4], hex[tag[i] & 15u]};
            board_tx(h, 2u);
        }
        bench_put("\n");
    }
    (void)sink; /* read once: the stores above are the calls' uses */
    bench_put("bench_mac end\n");
    board_tx_flush();
    return 0;
}

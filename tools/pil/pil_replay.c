/*
 * tools/pil/pil_replay.c - build/bin/pil_replay: the closed-loop inputs and outputs of a
 * scenario from the in-process harness (tools/harness/harness.h, x86-64), as a script that a
 * replaying SLCAN peer (robot-bench pil-peer) plays to the bare-metal image. Not a CMocka test.
 *
 *   pil_replay --scenario F --periods N --out FILE
 *
 * Period k of the harness gives the state k the app stepped on and the command k it computed.
 * FILE has, per period, the line
 *   P k u0 u1 m0 m1         the harness app's command k: u as float bits (hex), the modes (n
 *                           u and n modes for a scenario of n joints other than 2)
 * followed by the state's 4 frames as SLCAN lines (msgs/can_codec.h with E2E Profile 2, one state
 * encoder for the whole run, so the E2E counters run on; msgs/slcan.h), for n joints other than 2
 * its one CAN FD frame as a 'b' line (msgs/can_fd_codec.h), cmd_seq NO_SEQ for state 0
 * and k - 1 for state k (state k answers command k - 1, as `host_sim serve` in lockstep), send
 * stamps (k + 1) ms. The image steps on exactly these states, so its commands must equal the
 * harness app's bit for bit wherever both compute the same function of the same inputs (the
 * image's C is the same; only the compiler, the FPU and libm differ).
 *
 * Exit status: 0 written; 1 FILE not written; 2 usage or scenario error (one line).
 */
#include <getopt.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "msgs/can_codec.h"
#include "msgs/can_fd_codec.h"
#include "msgs/slcan.h"
#include "tools/harness/harness.h"

static harness_t h; /* large: static storage (host code) */

int main(int argc, char **argv)
{
    const char *scen = NULL, *out_path = NULL;
    long periods = 0;
    static const struct option opts[] = {{"scenario", required_argument, NULL, 's'},
                                         {"periods", required_argument, NULL, 'n'},
                                         {"out", required_argument, NULL, 'o'},
                                         {NULL, 0, NULL, 0}};
    int c;
    while ((c = getopt_long(argc, argv, "", opts, NULL)) != -1) {
        switch (c) {
        case 's': scen = optarg; break;
        case 'n': periods = strtol(optarg, NULL, 10); break;
        case 'o': out_path = optarg; break;
        default: return 2;
        }
    }
    if (scen == NULL || out_path == NULL || periods <= 0 || periods > 10000000) {
        fputs("usage: pil_replay --scenario F --periods N (1..1e7) --out FILE\n", stderr);
        return 2;
    }
    char err[512];
    if (harness_load(&h, scen, err, sizeof err) != 0) {
        fprintf(stderr, "pil_replay: %s\n", err);
        return 2;
    }
    FILE *f = fopen(out_path, "w");
    if (f == NULL) {
        fprintf(stderr, "pil_replay: cannot write %s\n", out_path);
        return 1;
    }
    const unsigned nj = h.app.cfg.n_joints;
    can_codec_state_tx_t tx;
    can_fd_tx_t fd_tx;
    can_codec_state_tx_init(&tx);
    const int fd = can_fd_state_tx_init(&fd_tx, nj, CAN_CODEC_E2E_DEFAULT) == 0;
    for (long k = 0; k < periods; ++k) {
        harness_step(&h);
        wire_state_t st = h.state;
        st.cmd_seq = k == 0 ? CYCLE_NO_SEQ : (uint32_t)(k - 1);
        st.t_send_ns = (uint64_t)(k + 1) * 1000000u;
        st.t_cmd_rx_ns = st.t_send_ns;
        uint32_t u[APP_MAX_JOINTS];
        memcpy(u, h.cmd.u, sizeof u);
        fprintf(f, "P %ld", k);
        for (unsigned j = 0u; j < nj; ++j) {
            fprintf(f, " %08x", (unsigned)u[j]);
        }
        for (unsigned j = 0u; j < nj; ++j) {
            fprintf(f, " %u", (unsigned)h.cmd.mode[j]);
        }
        fputc('\n', f);
        if (fd) {
            can_fd_frame_t ff;
            char line[SLCAN_FD_FRAME_CHARS + 1u];
            can_fd_state_encode(&fd_tx, &st, &ff);
            const size_t n = slcan_encode_fd(&ff, 1, line, sizeof line);
            line[n - 1u] = '\0';
            fprintf(f, "%s\n", line);
            continue;
        }
        can_codec_frame_t fr[CAN_CODEC_STATE_FRAMES];
        can_codec_state_encode(&tx, &st, fr);
        for (unsigned j = 0u; j < CAN_CODEC_STATE_FRAMES; ++j) {
            char line[SLCAN_FRAME_CHARS + 1u];
            const size_t n = slcan_encode(&fr[j], line, sizeof line);
            line[n - 1u] = '\0'; /* the '\r' becomes the file's newline */
            fprintf(f, "%s\n", line);
        }
    }
    if (fclose(f) != 0) {
        fprintf(stderr, "pil_replay: error writing %s\n", out_path);
        return 1;
    }
    return 0;
}

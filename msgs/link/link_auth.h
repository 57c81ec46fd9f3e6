/*
 * msgs/link/link_auth.h - internal: the key of an authenticated link (`#auth=KEYFILE`), for every
 * backend that takes one (lcm://, socketcan://, slcan://). Not for users of the link.
 *
 * The key file: 32 bytes as 64 hex digits on one line (or 32 raw bytes), a regular file of mode
 * 0600 (no access for group and others: another mode is refused). Each use derives its own
 * SipHash-2-4 key from it (keyed BLAKE2b, libsodium crypto_generichash, of a label naming the use),
 * so the LCM tag and the CAN tag never share a key. No cryptography is written here: libsodium's.
 */
#ifndef MSGS_LINK_LINK_AUTH_H
#define MSGS_LINK_LINK_AUTH_H

#include <stddef.h>
#include <stdint.h>

#define LINK_AUTH_KEY_BYTES 32u /**< the file's key */
#define LINK_AUTH_SIP_BYTES 16u /**< a SipHash-2-4 key (crypto_shorthash_KEYBYTES) */

/** The fragment "#auth=" in a URL's rest: the key file's path after it (to the end), or NULL when
 *  there is none; *before (non-NULL) the length of what precedes it (strlen when none). */
const char *link_auth_fragment(const char *url_rest, size_t *before);

/**
 * Read the key file at path into key: 0, or -1 with one line in err prefixed by what (e.g.
 * "lcm", "socketcan"): "WHAT: auth key PATH: mode 644, must be 0600 (chmod 600 PATH)", "WHAT: auth
 * key PATH: want 64 hex digits or 32 bytes", the OS error, or libsodium failing to start.
 */
int link_auth_load_key(const char *what, const char *path, unsigned char key[LINK_AUTH_KEY_BYTES],
                       char *err, size_t err_len);

/** The SipHash-2-4 key of one use (label, NUL-terminated) from the file's key: 0, or -1. */
int link_auth_derive(const unsigned char key[LINK_AUTH_KEY_BYTES], const char *label,
                     unsigned char out[LINK_AUTH_SIP_BYTES]);

/** SipHash-2-4 (libsodium crypto_shorthash) of msg[0..n) under the LINK_AUTH_SIP_BYTES key at
 *  sip_key: the 8-byte MAC in out (the can_fd_mac_t function of the CAN frame backends). */
void link_auth_siphash(const void *sip_key, const uint8_t *msg, size_t n, uint8_t out[8]);

/** Wipe n bytes of key material (sodium_memzero). */
void link_auth_wipe(void *p, size_t n);

#endif /* MSGS_LINK_LINK_AUTH_H */

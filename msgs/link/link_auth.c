/* msgs/link/link_auth.c - the key of an authenticated link; see link_auth.h. */
#include "msgs/link/link_auth.h"

#include <errno.h>
#include <stdio.h>
#include <string.h>
#include <sys/stat.h>

#include <sodium.h>

typedef char check_sizes[(LINK_AUTH_KEY_BYTES == crypto_auth_KEYBYTES &&
                          LINK_AUTH_SIP_BYTES == crypto_shorthash_KEYBYTES &&
                          crypto_shorthash_BYTES == 8u) ? 1 : -1];

const char *link_auth_fragment(const char *url_rest, size_t *before)
{
    const char *h = strstr(url_rest, "#auth=");
    if (before != NULL) {
        *before = h != NULL ? (size_t)(h - url_rest) : strlen(url_rest);
    }
    return h != NULL ? h + strlen("#auth=") : NULL;
}

int link_auth_load_key(const char *what, const char *path, unsigned char key[LINK_AUTH_KEY_BYTES],
                       char *err, size_t err_len)
{
    struct stat sb;
    char buf[80];
    size_t n, bin_len = 0u;
    FILE *f;
    if (sodium_init() < 0) {
        (void)snprintf(err, err_len, "%s: auth: libsodium cannot start", what);
        return -1;
    }
    if (stat(path, &sb) != 0) {
        (void)snprintf(err, err_len, "%s: auth key %s: %s", what, path, strerror(errno));
        return -1;
    }
    if (!S_ISREG(sb.st_mode) || (sb.st_mode & 077u) != 0u) {
        (void)snprintf(err, err_len, "%s: auth key %s: mode %03o, must be 0600 (chmod 600 %s)",
                       what, path, (unsigned)(sb.st_mode & 0777u), path);
        return -1;
    }
    f = fopen(path, "rb");
    if (f == NULL) {
        (void)snprintf(err, err_len, "%s: auth key %s: %s", what, path, strerror(errno));
        return -1;
    }
    n = fread(buf, 1u, sizeof buf, f);
    (void)fclose(f);
    if (n == LINK_AUTH_KEY_BYTES) {
        memcpy(key, buf, n);
    } else if (n < 2u * LINK_AUTH_KEY_BYTES ||
               sodium_hex2bin(key, LINK_AUTH_KEY_BYTES, buf, n, "\n", &bin_len, NULL) != 0 ||
               bin_len != LINK_AUTH_KEY_BYTES) {
        sodium_memzero(buf, sizeof buf);
        (void)snprintf(err, err_len, "%s: auth key %s: want 64 hex digits or 32 bytes", what, path);
        return -1;
    }
    sodium_memzero(buf, sizeof buf);
    return 0;
}

int link_auth_derive(const unsigned char key[LINK_AUTH_KEY_BYTES], const char *label,
                     unsigned char out[LINK_AUTH_SIP_BYTES])
{
    return crypto_generichash(out, LINK_AUTH_SIP_BYTES, (const unsigned char *)label, strlen(label),
                              key, LINK_AUTH_KEY_BYTES) != 0 ? -1 : 0;
}

void link_auth_siphash(const void *sip_key, const uint8_t *msg, size_t n, uint8_t out[8])
{
    (void)crypto_shorthash(out, msg, (unsigned long long)n, sip_key);
}

void link_auth_wipe(void *p, size_t n)
{
    sodium_memzero(p, n);
}

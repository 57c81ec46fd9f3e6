/*
 * tests/common/crc32_ref.h - CRC-32 (IEEE 802.3 / zlib: reflected poly 0xEDB88320, init and
 * xor-out 0xFFFFFFFF) by its definition, one bit at a time, independent of the table-driven
 * e2e_crc32 of msgs/e2e.c that the tests check against it. Header only (static inline): include
 * it after <stdint.h> and <stddef.h>. Cost: 8 shift/xor steps per byte.
 */
#ifndef TESTS_COMMON_CRC32_REF_H
#define TESTS_COMMON_CRC32_REF_H

#include <stddef.h>
#include <stdint.h>

/* CRC-32 of d[0..n), the bytes [zero_from, n) taken as zeros (an LCM message's crc field when
 * zero_from = n - 4; zero_from >= n: every byte as it is). */
static inline uint32_t crc32_ref(const uint8_t *d, size_t n, size_t zero_from)
{
    uint32_t crc = 0xFFFFFFFFu;
    size_t i;
    unsigned b;
    for (i = 0u; i < n; i++) {
        crc ^= i < zero_from ? d[i] : 0u;
        for (b = 0u; b < 8u; b++) {
            crc = (crc & 1u) != 0u ? (crc >> 1) ^ 0xEDB88320u : crc >> 1;
        }
    }
    return crc ^ 0xFFFFFFFFu;
}

#endif /* TESTS_COMMON_CRC32_REF_H */

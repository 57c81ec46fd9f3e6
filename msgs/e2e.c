/* msgs/e2e.c - see e2e.h for the contract. */
#include "msgs/e2e.h"

/* Running CRC-8 register (poly, not reflected) without the final xor, so the data id and the
 * frame bytes form one continuous CRC. Bitwise (no table) to keep ROM small; 8 steps per byte. */
static uint8_t crc8_update_poly(uint8_t crc, const uint8_t *data, size_t len, unsigned poly)
{
    size_t i;
    for (i = 0u; i < len; i++) {
        unsigned bit;
        crc = (uint8_t)(crc ^ data[i]);
        for (bit = 0u; bit < 8u; bit++) {
            unsigned shifted = (unsigned)crc << 1;
            crc = (uint8_t)(((crc & 0x80u) != 0u ? (shifted ^ poly) : shifted) & 0xFFu);
        }
    }
    return crc;
}

#define POLY_J1850 0x1Du
#define POLY_H2F 0x2Fu

static uint8_t crc8_update(uint8_t crc, const uint8_t *data, size_t len)
{
    return crc8_update_poly(crc, data, len, POLY_J1850);
}

uint8_t e2e_crc8_h2f(const uint8_t *data, size_t len)
{
    return (uint8_t)(crc8_update_poly(0xFFu, data, len, POLY_H2F) ^ 0xFFu);
}

unsigned e2e_counter_mod(e2e_profile_t profile)
{
    return profile == e2e_profile_01 ? E2E_COUNTER_MOD
                                     : (profile == e2e_profile_02 ? E2E_P02_COUNTER_MOD : 0u);
}

uint8_t e2e_p02_data_id(uint16_t data_id, uint8_t counter)
{
    (void)counter; /* a constant list: see the header */
    return (uint8_t)(data_id & 0xFFu);
}

/* len in [E2E_P01_MIN_LEN, E2E_P01_MAX_LEN] */
static uint8_t p02_crc(uint16_t data_id, const uint8_t *data, size_t len)
{
    const uint8_t id = e2e_p02_data_id(data_id, (uint8_t)(data[1] & 0x0Fu));
    uint8_t crc = crc8_update_poly(0xFFu, &data[1], len - 1u, POLY_H2F);
    crc = crc8_update_poly(crc, &id, 1u, POLY_H2F);
    return (uint8_t)(crc ^ 0xFFu);
}

uint8_t e2e_crc8_j1850(const uint8_t *data, size_t len)
{
    return (uint8_t)(crc8_update(0xFFu, data, len) ^ 0xFFu);
}

uint32_t e2e_crc32(const uint8_t *data, size_t len)
{
    uint32_t crc = 0xFFFFFFFFu;
    size_t i;
    for (i = 0u; i < len; i++) {
        unsigned bit;
        crc ^= data[i];
        for (bit = 0u; bit < 8u; bit++) {
            crc = (crc & 1u) != 0u ? (crc >> 1) ^ 0xEDB88320u : (crc >> 1);
        }
    }
    return crc ^ 0xFFFFFFFFu;
}

static uint8_t p01_crc(uint16_t data_id, const uint8_t *data, size_t len)
{
    uint8_t id[2];
    uint8_t crc;
    id[0] = (uint8_t)(data_id & 0xFFu);
    id[1] = (uint8_t)(data_id >> 8);
    crc = crc8_update(0xFFu, id, 2u);
    crc = crc8_update(crc, &data[1], len - 1u);
    return (uint8_t)(crc ^ 0xFFu);
}

void e2e_tx_init(e2e_tx_t *self, uint16_t data_id)
{
    (void)e2e_tx_init_profile(self, e2e_profile_01, data_id);
}

int e2e_tx_init_profile(e2e_tx_t *self, e2e_profile_t profile, uint16_t data_id)
{
    const int known = e2e_counter_mod(profile) != 0u;
    self->data_id = data_id;
    self->counter = 0u;
    self->profile = (uint8_t)(known ? profile : e2e_profile_01);
    return known ? 0 : -1;
}

uint8_t e2e_tx_next_counter(e2e_tx_t *self)
{
    uint8_t c = self->counter;
    self->counter = (uint8_t)((c + 1u) % e2e_counter_mod((e2e_profile_t)self->profile));
    return c;
}

int e2e_p01_protect(e2e_tx_t *self, uint8_t *data, size_t len)
{
    if (len < E2E_P01_MIN_LEN || len > E2E_P01_MAX_LEN || self->profile != (uint8_t)e2e_profile_01) {
        return -1;
    }
    data[1] = (uint8_t)((data[1] & 0xF0u) | e2e_tx_next_counter(self));
    data[0] = p01_crc(self->data_id, data, len);
    return 0;
}

int e2e_p02_protect(e2e_tx_t *self, uint8_t *data, size_t len)
{
    if (len < E2E_P01_MIN_LEN || len > E2E_P01_MAX_LEN || self->profile != (uint8_t)e2e_profile_02) {
        return -1;
    }
    data[1] = (uint8_t)((data[1] & 0xF0u) | e2e_tx_next_counter(self));
    data[0] = p02_crc(self->data_id, data, len);
    return 0;
}

int e2e_protect(e2e_tx_t *self, uint8_t *data, size_t len)
{
    return self->profile == (uint8_t)e2e_profile_02 ? e2e_p02_protect(self, data, len)
                                                    : e2e_p01_protect(self, data, len);
}

int e2e_rx_init(e2e_rx_t *self, uint16_t data_id, uint8_t max_delta_counter)
{
    return e2e_rx_init_profile(self, e2e_profile_01, data_id, max_delta_counter);
}

int e2e_rx_init_profile(e2e_rx_t *self, e2e_profile_t profile, uint16_t data_id,
                        uint8_t max_delta_counter)
{
    unsigned i;
    int rc = 0;
    unsigned mod = e2e_counter_mod(profile);
    if (mod == 0u) {
        profile = e2e_profile_01;
        mod = E2E_COUNTER_MOD;
        rc = -1;
    }
    self->data_id = data_id;
    self->profile = (uint8_t)profile;
    if (max_delta_counter < 1u || max_delta_counter >= mod) {
        max_delta_counter = 1u;
        rc = -1;
    }
    self->max_delta_counter = max_delta_counter;
    for (i = 0u; i < (unsigned)E2E_STATUS_COUNT; i++) {
        self->count[i] = 0u;
    }
    self->lost = 0u;
    e2e_rx_reset(self);
    return rc;
}

void e2e_rx_reset(e2e_rx_t *self)
{
    self->last_counter = 0u;
    self->wait_first = 1u;
}

e2e_status_t e2e_rx_update(e2e_rx_t *self, int crc_ok, uint8_t counter)
{
    e2e_status_t st;
    const unsigned mod = e2e_counter_mod((e2e_profile_t)self->profile);
    if (crc_ok == 0 || counter >= mod) {
        st = e2e_status_wrong_crc;
    } else if (self->wait_first != 0u) {
        st = e2e_status_initial;
        self->wait_first = 0u;
        self->last_counter = counter;
    } else {
        /* Both in 0..mod-1, so counter + mod - last is in 1..2 mod - 1 and never wraps. */
        unsigned delta = ((unsigned)counter + mod - self->last_counter) % mod;
        if (delta == 0u) {
            st = e2e_status_repeated;
        } else if (delta == 1u) {
            st = e2e_status_ok;
            self->last_counter = counter;
        } else if (delta <= self->max_delta_counter) {
            st = e2e_status_ok_some_lost;
            self->last_counter = counter;
            self->lost = (self->lost <= UINT32_MAX - (delta - 1u)) ? self->lost + (delta - 1u)
                                                                    : UINT32_MAX;
        } else {
            /* Re-synchronise: AUTOSAR P01 waits for a sync count here; we accept the new
             * reference at once so one stale frame costs one rejected frame, not several. */
            st = e2e_status_wrong_sequence;
            self->last_counter = counter;
        }
    }
    self->count[st]++;
    return st;
}

static e2e_status_t check_as(e2e_rx_t *self, e2e_profile_t profile, const uint8_t *data, size_t len)
{
    if (self->profile != (uint8_t)profile) {
        return e2e_rx_update(self, 0, 0u);
    }
    return e2e_rx_update(self, e2e_frame_crc_ok(profile, self->data_id, data, len),
                         len >= E2E_P01_MIN_LEN ? (uint8_t)(data[1] & 0x0Fu) : 0u);
}

e2e_status_t e2e_p01_check(e2e_rx_t *self, const uint8_t *data, size_t len)
{
    return check_as(self, e2e_profile_01, data, len);
}

e2e_status_t e2e_p02_check(e2e_rx_t *self, const uint8_t *data, size_t len)
{
    return check_as(self, e2e_profile_02, data, len);
}

e2e_status_t e2e_check(e2e_rx_t *self, const uint8_t *data, size_t len)
{
    return check_as(self, (e2e_profile_t)self->profile, data, len);
}

int e2e_frame_crc_ok(e2e_profile_t profile, uint16_t data_id, const uint8_t *data, size_t len)
{
    if (len < E2E_P01_MIN_LEN || len > E2E_P01_MAX_LEN) {
        return 0;
    }
    if (profile == e2e_profile_01) {
        return p01_crc(data_id, data, len) == data[0] && (data[1] & 0x0Fu) < E2E_COUNTER_MOD;
    }
    return profile == e2e_profile_02 && p02_crc(data_id, data, len) == data[0];
}

int e2e_status_usable(e2e_status_t status)
{
    return status == e2e_status_ok || status == e2e_status_ok_some_lost ||
           status == e2e_status_initial;
}

const char *e2e_status_name(e2e_status_t status)
{
    switch (status) {
    case e2e_status_ok: return "ok";
    case e2e_status_initial: return "initial";
    case e2e_status_repeated: return "repeated";
    case e2e_status_wrong_sequence: return "wrong_sequence";
    case e2e_status_wrong_crc: return "wrong_crc";
    case e2e_status_ok_some_lost: return "ok_some_lost";
    default: return "?";
    }
}

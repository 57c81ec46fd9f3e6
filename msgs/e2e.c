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

/* crc32_table[i]: the register after 8 bit-steps (reflected poly 0xEDB88320) starting from i, so
 * one byte costs one lookup, one shift and two xors instead of 8 conditional steps. Const data
 * (1 KiB of ROM); tests/msgs/test_e2e.c checks it against the bit-wise definition. */
static const uint32_t crc32_table[256] = {
    0x00000000u, 0x77073096u, 0xEE0E612Cu, 0x990951BAu, 0x076DC419u, 0x706AF48Fu,
    0xE963A535u, 0x9E6495A3u, 0x0EDB8832u, 0x79DCB8A4u, 0xE0D5E91Eu, 0x97D2D988u,
    0x09B64C2Bu, 0x7EB17CBDu, 0xE7B82D07u, 0x90BF1D91u, 0x1DB71064u, 0x6AB020F2u,
    0xF3B97148u, 0x84BE41DEu, 0x1ADAD47Du, 0x6DDDE4EBu, 0xF4D4B551u, 0x83D385C7u,
    0x136C9856u, 0x646BA8C0u, 0xFD62F97Au, 0x8A65C9ECu, 0x14015C4Fu, 0x63066CD9u,
    0xFA0F3D63u, 0x8D080DF5u, 0x3B6E20C8u, 0x4C69105Eu, 0xD56041E4u, 0xA2677172u,
    0x3C03E4D1u, 0x4B04D447u, 0xD20D85FDu, 0xA50AB56Bu, 0x35B5A8FAu, 0x42B2986Cu,
    0xDBBBC9D6u, 0xACBCF940u, 0x32D86CE3u, 0x45DF5C75u, 0xDCD60DCFu, 0xABD13D59u,
    0x26D930ACu, 0x51DE003Au, 0xC8D75180u, 0xBFD06116u, 0x21B4F4B5u, 0x56B3C423u,
    0xCFBA9599u, 0xB8BDA50Fu, 0x2802B89Eu, 0x5F058808u, 0xC60CD9B2u, 0xB10BE924u,
    0x2F6F7C87u, 0x58684C11u, 0xC1611DABu, 0xB6662D3Du, 0x76DC4190u, 0x01DB7106u,
    0x98D220BCu, 0xEFD5102Au, 0x71B18589u, 0x06B6B51Fu, 0x9FBFE4A5u, 0xE8B8D433u,
    0x7807C9A2u, 0x0F00F934u, 0x9609A88Eu, 0xE10E9818u, 0x7F6A0DBBu, 0x086D3D2Du,
    0x91646C97u, 0xE6635C01u, 0x6B6B51F4u, 0x1C6C6162u, 0x856530D8u, 0xF262004Eu,
    0x6C0695EDu, 0x1B01A57Bu, 0x8208F4C1u, 0xF50FC457u, 0x65B0D9C6u, 0x12B7E950u,
    0x8BBEB8EAu, 0xFCB9887Cu, 0x62DD1DDFu, 0x15DA2D49u, 0x8CD37CF3u, 0xFBD44C65u,
    0x4DB26158u, 0x3AB551CEu, 0xA3BC0074u, 0xD4BB30E2u, 0x4ADFA541u, 0x3DD895D7u,
    0xA4D1C46Du, 0xD3D6F4FBu, 0x4369E96Au, 0x346ED9FCu, 0xAD678846u, 0xDA60B8D0u,
    0x44042D73u, 0x33031DE5u, 0xAA0A4C5Fu, 0xDD0D7CC9u, 0x5005713Cu, 0x270241AAu,
    0xBE0B1010u, 0xC90C2086u, 0x5768B525u, 0x206F85B3u, 0xB966D409u, 0xCE61E49Fu,
    0x5EDEF90Eu, 0x29D9C998u, 0xB0D09822u, 0xC7D7A8B4u, 0x59B33D17u, 0x2EB40D81u,
    0xB7BD5C3Bu, 0xC0BA6CADu, 0xEDB88320u, 0x9ABFB3B6u, 0x03B6E20Cu, 0x74B1D29Au,
    0xEAD54739u, 0x9DD277AFu, 0x04DB2615u, 0x73DC1683u, 0xE3630B12u, 0x94643B84u,
    0x0D6D6A3Eu, 0x7A6A5AA8u, 0xE40ECF0Bu, 0x9309FF9Du, 0x0A00AE27u, 0x7D079EB1u,
    0xF00F9344u, 0x8708A3D2u, 0x1E01F268u, 0x6906C2FEu, 0xF762575Du, 0x806567CBu,
    0x196C3671u, 0x6E6B06E7u, 0xFED41B76u, 0x89D32BE0u, 0x10DA7A5Au, 0x67DD4ACCu,
    0xF9B9DF6Fu, 0x8EBEEFF9u, 0x17B7BE43u, 0x60B08ED5u, 0xD6D6A3E8u, 0xA1D1937Eu,
    0x38D8C2C4u, 0x4FDFF252u, 0xD1BB67F1u, 0xA6BC5767u, 0x3FB506DDu, 0x48B2364Bu,
    0xD80D2BDAu, 0xAF0A1B4Cu, 0x36034AF6u, 0x41047A60u, 0xDF60EFC3u, 0xA867DF55u,
    0x316E8EEFu, 0x4669BE79u, 0xCB61B38Cu, 0xBC66831Au, 0x256FD2A0u, 0x5268E236u,
    0xCC0C7795u, 0xBB0B4703u, 0x220216B9u, 0x5505262Fu, 0xC5BA3BBEu, 0xB2BD0B28u,
    0x2BB45A92u, 0x5CB36A04u, 0xC2D7FFA7u, 0xB5D0CF31u, 0x2CD99E8Bu, 0x5BDEAE1Du,
    0x9B64C2B0u, 0xEC63F226u, 0x756AA39Cu, 0x026D930Au, 0x9C0906A9u, 0xEB0E363Fu,
    0x72076785u, 0x05005713u, 0x95BF4A82u, 0xE2B87A14u, 0x7BB12BAEu, 0x0CB61B38u,
    0x92D28E9Bu, 0xE5D5BE0Du, 0x7CDCEFB7u, 0x0BDBDF21u, 0x86D3D2D4u, 0xF1D4E242u,
    0x68DDB3F8u, 0x1FDA836Eu, 0x81BE16CDu, 0xF6B9265Bu, 0x6FB077E1u, 0x18B74777u,
    0x88085AE6u, 0xFF0F6A70u, 0x66063BCAu, 0x11010B5Cu, 0x8F659EFFu, 0xF862AE69u,
    0x616BFFD3u, 0x166CCF45u, 0xA00AE278u, 0xD70DD2EEu, 0x4E048354u, 0x3903B3C2u,
    0xA7672661u, 0xD06016F7u, 0x4969474Du, 0x3E6E77DBu, 0xAED16A4Au, 0xD9D65ADCu,
    0x40DF0B66u, 0x37D83BF0u, 0xA9BCAE53u, 0xDEBB9EC5u, 0x47B2CF7Fu, 0x30B5FFE9u,
    0xBDBDF21Cu, 0xCABAC28Au, 0x53B39330u, 0x24B4A3A6u, 0xBAD03605u, 0xCDD70693u,
    0x54DE5729u, 0x23D967BFu, 0xB3667A2Eu, 0xC4614AB8u, 0x5D681B02u, 0x2A6F2B94u,
    0xB40BBE37u, 0xC30C8EA1u, 0x5A05DF1Bu, 0x2D02EF8Du
};

uint32_t e2e_crc32(const uint8_t *data, size_t len)
{
    uint32_t crc = 0xFFFFFFFFu;
    size_t i;
    for (i = 0u; i < len; i++) {
        crc = crc32_table[(crc ^ data[i]) & 0xFFu] ^ (crc >> 8);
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
    self->conflicts = 0u;
    e2e_rx_reset(self);
    return rc;
}

void e2e_rx_reset(e2e_rx_t *self)
{
    self->last_counter = 0u;
    self->wait_first = 1u;
    self->have_cand = 0u;
    self->cand_counter = 0u;
    self->have_last_data = 0u;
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
        const unsigned delta = ((unsigned)counter + mod - self->last_counter) % mod;
        const unsigned cd = ((unsigned)counter + mod - self->cand_counter) % mod;
        if (delta == 1u) {
            st = e2e_status_ok;
            self->last_counter = counter;
            self->have_cand = 0u; /* the reference's stream is alive: the candidate is forgotten */
        } else if (delta >= 2u && delta <= self->max_delta_counter) {
            st = e2e_status_ok_some_lost;
            self->last_counter = counter;
            self->have_cand = 0u;
            self->lost = (self->lost <= UINT32_MAX - (delta - 1u)) ? self->lost + (delta - 1u)
                                                                    : UINT32_MAX;
        } else if (self->have_cand != 0u && cd >= 1u && cd <= self->max_delta_counter) {
            /* Re-synchronise only on a confirmed candidate (e2e.h), so that one forged or stale
             * frame never moves the reference. Tried before "repeated": a stale frame accepted
             * inside the window (a counter that wrapped) can leave the reference one period
             * ahead, and the genuine stream then meets it with delta 0 (the campaign's delayed
             * message followed by a drop). */
            st = e2e_status_ok_some_lost;
            self->last_counter = counter;
            self->have_cand = 0u;
            self->lost = (self->lost <= UINT32_MAX - (cd - 1u)) ? self->lost + (cd - 1u)
                                                                 : UINT32_MAX;
        } else if (delta == 0u) {
            st = e2e_status_repeated;
        } else {
            st = e2e_status_wrong_sequence;
            self->cand_counter = counter;
            self->have_cand = 1u;
        }
    }
    self->count[st]++;
    return st;
}

/* A repeated counter: a conflict when the bytes differ from the usable frame of that counter. */
static int frame_differs(const e2e_rx_t *self, const uint8_t *data, size_t len)
{
    size_t i;
    if (self->have_last_data == 0u || len != self->last_len) {
        return self->have_last_data != 0u;
    }
    for (i = 0u; i < len; i++) {
        if (data[i] != self->last_data[i]) {
            return 1;
        }
    }
    return 0;
}

static e2e_status_t check_as(e2e_rx_t *self, e2e_profile_t profile, const uint8_t *data, size_t len)
{
    e2e_status_t st;
    size_t i;
    if (self->profile != (uint8_t)profile) {
        return e2e_rx_update(self, 0, 0u);
    }
    st = e2e_rx_update(self, e2e_frame_crc_ok(profile, self->data_id, data, len),
                       len >= E2E_P01_MIN_LEN ? (uint8_t)(data[1] & 0x0Fu) : 0u);
    if (st == e2e_status_repeated && frame_differs(self, data, len)) {
        self->conflicts = self->conflicts < UINT32_MAX ? self->conflicts + 1u : UINT32_MAX;
    } else if (e2e_status_usable(st)) {
        for (i = 0u; i < len; i++) { /* len is in [E2E_P01_MIN_LEN, E2E_P01_MAX_LEN] here */
            self->last_data[i] = data[i];
        }
        self->last_len = (uint8_t)len;
        self->have_last_data = 1u;
    }
    return st;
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

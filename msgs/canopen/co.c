/* msgs/canopen/co.c - the shared CANopen framing; see co.h. */
#include "msgs/canopen/co.h"

#include <string.h>

static const uint32_t abort_codes[CO_SDO_AB_KINDS] = {
    CO_SDO_AB_TOGGLE,    CO_SDO_AB_TIMEOUT,   CO_SDO_AB_COMMAND,  CO_SDO_AB_WRITE_ONLY,
    CO_SDO_AB_READ_ONLY, CO_SDO_AB_NO_OBJECT, CO_SDO_AB_NO_MAP,   CO_SDO_AB_MAP_LEN,
    CO_SDO_AB_TYPE_LEN,  CO_SDO_AB_NO_SUB,    CO_SDO_AB_VALUE,    CO_SDO_AB_GENERAL,
    CO_SDO_AB_STATE};

uint16_t co_get_u16(const uint8_t *p)
{
    return (uint16_t)((unsigned)p[0] | ((unsigned)p[1] << 8));
}

uint32_t co_get_u32(const uint8_t *p)
{
    return (uint32_t)p[0] | ((uint32_t)p[1] << 8) | ((uint32_t)p[2] << 16) | ((uint32_t)p[3] << 24);
}

void co_put_u16(uint8_t *p, uint16_t v)
{
    p[0] = (uint8_t)(v & 0xFFu);
    p[1] = (uint8_t)(v >> 8);
}

void co_put_u32(uint8_t *p, uint32_t v)
{
    p[0] = (uint8_t)(v & 0xFFu);
    p[1] = (uint8_t)((v >> 8) & 0xFFu);
    p[2] = (uint8_t)((v >> 16) & 0xFFu);
    p[3] = (uint8_t)(v >> 24);
}

unsigned co_sdo_abort_slot(uint32_t code)
{
    unsigned k;
    for (k = 0u; k < CO_SDO_AB_KINDS; k++) {
        if (abort_codes[k] == code) {
            return k;
        }
    }
    return CO_SDO_AB_KINDS;
}

uint32_t co_sdo_abort_code(unsigned k)
{
    return k < CO_SDO_AB_KINDS ? abort_codes[k] : 0u;
}

void co_frame_heartbeat(co_frame_t *f, uint8_t node, uint8_t state)
{
    memset(f, 0, sizeof *f);
    f->id = CO_COB_HEARTBEAT + node;
    f->dlc = 1u;
    f->data[0] = state;
}

void co_frame_emcy(co_frame_t *f, uint32_t cob, uint16_t code, uint8_t err_reg, uint32_t info)
{
    memset(f, 0, sizeof *f);
    f->id = cob & CO_COB_ID_MASK;
    f->dlc = 8u;
    co_put_u16(f->data, code);
    f->data[2] = err_reg;
    co_put_u32(f->data + 4, info);
}

void co_frame_sdo_abort(co_frame_t *f, uint32_t cob, uint16_t index, uint8_t sub, uint32_t code)
{
    memset(f, 0, sizeof *f);
    f->id = cob & CO_COB_ID_MASK;
    f->dlc = 8u;
    f->data[0] = (uint8_t)(CO_SDO_CS_ABORT << 5);
    co_put_u16(f->data + 1, index);
    f->data[3] = sub;
    co_put_u32(f->data + 4, code);
}

uint16_t co_gray16_to_count(uint16_t gray)
{
    unsigned b = gray, s;
    for (s = 1u; s < 16u; s <<= 1) {
        b ^= b >> s;
    }
    return (uint16_t)b;
}

uint16_t co_count_to_gray16(uint32_t count)
{
    return (uint16_t)((count ^ (count >> 1)) & 0xFFFFu);
}

void co_frame_nmt(co_frame_t *f, uint8_t cs, uint8_t node)
{
    memset(f, 0, sizeof *f);
    f->id = CO_COB_NMT;
    f->dlc = 2u;
    f->data[0] = cs;
    f->data[1] = node;
}

/* Little-endian 32-bit words from and to bytes, for the AES column words
 * (aes128.c, cmac.c). Any alignment; gcc makes each one ldr/str on the M4. */
#ifndef SEAMCTL_PROTOCOL_LE32_H
#define SEAMCTL_PROTOCOL_LE32_H

#include <stdint.h>

static inline uint32_t sc_le32_load(const uint8_t *p)
{
    return (uint32_t)p[0] | ((uint32_t)p[1] << 8) | ((uint32_t)p[2] << 16) | ((uint32_t)p[3] << 24);
}

static inline void sc_le32_store(uint8_t *p, uint32_t v)
{
    p[0] = (uint8_t)v;
    p[1] = (uint8_t)(v >> 8);
    p[2] = (uint8_t)(v >> 16);
    p[3] = (uint8_t)(v >> 24);
}

#endif /* SEAMCTL_PROTOCOL_LE32_H */

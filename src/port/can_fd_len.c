/* sc_can_fd_len(): the valid CAN FD payload lengths (ISO 11898-1 DLC 0..15);
 * sc_can_frame_is_valid(): what every port's send() accepts. */
#include <stdint.h>
#include "seamctl/port.h"

uint8_t sc_can_fd_len(uint8_t len)
{
    static const uint8_t valid[] = {8u, 12u, 16u, 20u, 24u, 32u, 48u, 64u};
    unsigned i;
    if (len <= 8u) {
        return len;
    }
    for (i = 1; i < sizeof valid / sizeof valid[0]; ++i) {
        if (len <= valid[i]) {
            return valid[i];
        }
    }
    return (uint8_t)SC_CAN_MAX_LEN;
}

int sc_can_frame_is_valid(const sc_can_frame *f)
{
    if (f->id > 0x7FFu || (f->flags & SC_CAN_FLAG_ERR) != 0u) {
        return 0;
    }
    if (f->len > SC_CAN_MAX_LEN || sc_can_fd_len(f->len) != f->len) {
        return 0;
    }
    if ((f->flags & SC_CAN_FLAG_FD) == 0u && (f->len > 8u || (f->flags & SC_CAN_FLAG_BRS) != 0u)) {
        return 0;
    }
    return 1;
}

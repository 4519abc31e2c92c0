/* Status names (sc_status_name) and the precision query (sc_real_is_float);
 * the shared internal helpers are in util.c. */
#include <stddef.h>
#include "seamctl/core.h"
#include "internal.h"

static const char *const status_names[] = {
    "SC_OK",
    "SC_ERR_NULL_ARG",
    "SC_ERR_NONFINITE_INPUT",
    "SC_ERR_ZERO_NORMAL",
    "SC_ERR_NONUNIT_NORMAL",
    "SC_ERR_BAD_COUNT",
    "SC_ERR_BAD_INDEX",
    "SC_ERR_BAD_PARAM",
    "SC_ERR_PARALLEL_PLANES",
    "SC_ERR_COINCIDENT_POINTS",
    "SC_ERR_TOOL_PARALLEL_TO_SEAM",
    "SC_ERR_COLLINEAR_POINTS",
    "SC_ERR_SEAM_IN_THIRD_PLANE",
    "SC_ERR_NO_ROTATION_AXIS",
    "SC_ERR_DEPENDENT_CONTACTS",
    "SC_ERR_DEPENDENT_BASIS",
    "SC_ERR_OVERSPECIFIED",
    "SC_ERR_CONTRADICTORY",
    "SC_ERR_SINGULAR",
    "SC_ERR_NONFINITE_RESULT",
    "SC_ERR_RANGE",
    "SC_ERR_BAD_FRAME",
    "SC_ERR_CRC",
    "SC_ERR_COUNTER",
    "SC_ERR_TIMEOUT",
    "SC_ERR_IO",
    "SC_ERR_NO_INTERFACE",
    "SC_ERR_NOT_FD",
    "SC_ERR_BUS_OFF",
    "SC_ERR_BAD_CONFIG",
    "SC_ERR_MAC",
    "SC_ERR_FRESHNESS",
};

/* one name per status, no more, no fewer (compile-time check) */
typedef char sc_status_names_complete[(sizeof(status_names) / sizeof(status_names[0]) == (size_t)SC_STATUS_COUNT) ? 1 : -1];

const char *sc_status_name(sc_status status)
{
    const unsigned idx = (unsigned)status;
    if (idx >= (unsigned)SC_STATUS_COUNT) {
        return "SC_ERR_UNKNOWN";
    }
    return status_names[idx];
}

int sc_real_is_float(void)
{
    return SC_REAL_IS_FLOAT;
}

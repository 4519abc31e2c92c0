/* bench_protocol: cost of encode and decode of every message (release build,
 * double), and of AES-128 and AES-CMAC (cmac.h: one block, the MAC of 32 and
 * 48 bytes, the verification of 48 bytes with an 8-byte tag), best of 7 runs
 * of 20000 calls each, written as JSON.
 *   build/bench/bench_protocol build/bench/protocol.json */
#include <stdint.h>
#include <stdio.h>
#include <string.h>
#include <time.h>

#include "seamctl/cmac.h"
#include "seamctl/protocol.h"

static double now_ns(void)
{
    struct timespec ts;
    (void)clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec * 1e9 + (double)ts.tv_nsec;
}

static volatile uint32_t sink;

/* ns per call of one MAC operation (op 0 AES block, 1 MAC of n bytes,
 * 2 verification of n bytes with an 8-byte tag), best of `runs` */
static double time_mac(const sc_cmac_key *k, int op, size_t n, int calls, int runs)
{
    uint8_t msg[48], mac[16];
    double best = 1e300;
    int run, i;
    for (i = 0; i < (int)sizeof msg; ++i) {
        msg[i] = (uint8_t)(i * 31 + 7);
    }
    sc_cmac(k, msg, n, mac);
    for (run = 0; run < runs; ++run) {
        const double t0 = now_ns();
        for (i = 0; i < calls; ++i) {
            msg[0] = (uint8_t)i;
            if (op == 0) {
                sc_aes128_encrypt(&k->aes, msg, mac);
                sink += mac[0];
            } else if (op == 1) {
                sc_cmac(k, msg, n, mac);
                sink += mac[0];
            } else {
                sink += (uint32_t)sc_cmac_verify(k, msg, n, mac, 8u);
            }
        }
        const double per_call = (now_ns() - t0) / calls;
        if (per_call < best) {
            best = per_call;
        }
    }
    return best;
}

int main(int argc, char **argv)
{
    enum { CALLS = 20000, RUNS = 7 };
    FILE *out = argc > 1 ? fopen(argv[1], "w") : stdout;
    unsigned k;
    if (out == NULL) {
        perror(argv[1]);
        return 1;
    }
    fprintf(out, "{\n  \"unit\": \"ns per call\",\n  \"scalar\": \"%s\",\n  \"messages\": {\n",
            SC_REAL_IS_FLOAT ? "float" : "double");
    for (k = 0; k < (unsigned)SC_PROTO_MSG_COUNT; ++k) {
        sc_proto_msg m, back;
        sc_can_frame f;
        double best_enc = 1e300, best_dec = 1e300;
        int run, i;
        memset(&m, 0, sizeof m);
        m.kind = (sc_proto_kind)k;
        if (sc_proto_encode(&m, &f) != SC_OK) {
            fprintf(stderr, "bench_protocol: encode of %s failed\n", sc_proto_msg_info(m.kind)->name);
            return 1;
        }
        for (run = 0; run < RUNS; ++run) {
            double t0 = now_ns(), t1;
            for (i = 0; i < CALLS; ++i) {
                m.counter = (uint8_t)i;
                sink += (uint32_t)sc_proto_encode(&m, &f) + f.data[0];
            }
            t1 = now_ns();
            if ((t1 - t0) / CALLS < best_enc) {
                best_enc = (t1 - t0) / CALLS;
            }
            t0 = now_ns();
            for (i = 0; i < CALLS; ++i) {
                sink += (uint32_t)sc_proto_decode(&f, &back) + back.counter;
            }
            t1 = now_ns();
            if ((t1 - t0) / CALLS < best_dec) {
                best_dec = (t1 - t0) / CALLS;
            }
        }
        fprintf(out, "    \"%s\": {\"len\": %u, \"encode\": %.1f, \"decode\": %.1f}%s\n",
                sc_proto_msg_info(m.kind)->name, (unsigned)f.len, best_enc, best_dec,
                k + 1u < (unsigned)SC_PROTO_MSG_COUNT ? "," : "");
        printf("%-12s %2u bytes  encode %6.1f ns  decode %6.1f ns\n", sc_proto_msg_info(m.kind)->name,
               (unsigned)f.len, best_enc, best_dec);
    }
    {
        static const uint8_t key[16] = {0x2b, 0x7e, 0x15, 0x16, 0x28, 0xae, 0xd2, 0xa6,
                                        0xab, 0xf7, 0x15, 0x88, 0x09, 0xcf, 0x4f, 0x3c}; /* RFC 4493's */
        sc_cmac_key ck;
        double t[4];
        sc_cmac_init(&ck, key);
        t[0] = time_mac(&ck, 0, 16u, CALLS, RUNS);
        t[1] = time_mac(&ck, 1, 32u, CALLS, RUNS);
        t[2] = time_mac(&ck, 1, 48u, CALLS, RUNS);
        t[3] = time_mac(&ck, 2, 48u, CALLS, RUNS);
        fprintf(out, "  },\n  \"cmac\": {\"aes_block\": %.1f, \"cmac32\": %.1f, \"cmac48\": %.1f, "
                     "\"verify48_tag8\": %.1f}\n}\n", t[0], t[1], t[2], t[3]);
        printf("AES block %.1f ns  CMAC 32 B %.1f ns  48 B %.1f ns  verify 48 B %.1f ns\n", t[0], t[1], t[2], t[3]);
    }
    if (out != stdout) {
        fclose(out);
    }
    return 0;
}

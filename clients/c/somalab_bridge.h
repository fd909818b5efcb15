/*
 * somalab_bridge.h: the somalab wire protocol (docs/protocol.md) for a robot's controller.
 *
 * Header-only C99: no heap, no globals, no floating-point library, byte-order independent;
 * it fits an Arduino- or Teensy-class board. The caller owns every buffer and the transport
 * (UDP socket, lwIP, a serial line that frames datagrams).
 *
 *   uint8_t buf[SB_PACKET_SIZE(16)];
 *   size_t n = sb_encode_values(buf, sizeof buf, SB_SENSORS, 0, session, seq, t, x, 4);
 *   ... send n bytes; receive m bytes into buf ...
 *   sb_header h; const uint8_t *payload;
 *   if (sb_decode(buf, m, &h, &payload) == SB_OK && h.kind == SB_MOTORS)
 *       for (i = 0; i < h.count; i++) y[i] = sb_value(&h, payload, i);
 */
#ifndef SOMALAB_BRIDGE_H
#define SOMALAB_BRIDGE_H

#include <stddef.h>
#include <stdint.h>
#include <string.h>

#define SB_VERSION 1
#define SB_HEADER_LEN 32
#define SB_TRAILER_LEN 4
/* Bytes of a packet carrying n f64 values (enough for n f32 values too). */
#define SB_PACKET_SIZE(n) (SB_HEADER_LEN + 8 * (n) + SB_TRAILER_LEN)

/* Message kinds (docs/protocol.md §3). */
enum sb_kind {
    SB_HELLO = 1,
    SB_SENSORS = 2,
    SB_MOTORS = 3,
    SB_PARAM = 4,
    SB_HEARTBEAT = 5,
    SB_BYE = 6,
    SB_ACK = 7
};

/* Header flags. */
#define SB_FLAG_F64 1      /* values are f64 (else f32) */
#define SB_FLAG_LOCKSTEP 2 /* hello: this robot waits for each answer */

/* Results of sb_decode; 0 is success. */
enum sb_error {
    SB_OK = 0,
    SB_E_SHORT = -1,
    SB_E_MAGIC = -2,
    SB_E_VERSION = -3,
    SB_E_KIND = -4,
    SB_E_LENGTH = -5,
    SB_E_CHECKSUM = -6,
    SB_E_LAYOUT = -7,
    SB_E_SPACE = -8 /* encode: the buffer is too small */
};

typedef struct {
    uint8_t kind;
    uint8_t flags;
    uint32_t session;
    uint32_t seq;
    double time;
    uint16_t count; /* values (sensors, motors) or payload bytes (hello, param, ack) */
} sb_header;

/* CRC-32 (IEEE 802.3, as zlib), bit by bit: no table in RAM. */
static inline uint32_t sb_crc32(const uint8_t *p, size_t n) {
    uint32_t c = 0xFFFFFFFFu;
    size_t i;
    int k;
    for (i = 0; i < n; i++) {
        c ^= p[i];
        for (k = 0; k < 8; k++) c = (c & 1u) ? (c >> 1) ^ 0xEDB88320u : c >> 1;
    }
    return c ^ 0xFFFFFFFFu;
}

static inline void sb_put_u16(uint8_t *p, uint16_t v) {
    p[0] = (uint8_t)v;
    p[1] = (uint8_t)(v >> 8);
}
static inline void sb_put_u32(uint8_t *p, uint32_t v) {
    int i;
    for (i = 0; i < 4; i++) p[i] = (uint8_t)(v >> (8 * i));
}
static inline void sb_put_u64(uint8_t *p, uint64_t v) {
    int i;
    for (i = 0; i < 8; i++) p[i] = (uint8_t)(v >> (8 * i));
}
static inline uint16_t sb_get_u16(const uint8_t *p) { return (uint16_t)(p[0] | (p[1] << 8)); }
static inline uint32_t sb_get_u32(const uint8_t *p) {
    return (uint32_t)p[0] | ((uint32_t)p[1] << 8) | ((uint32_t)p[2] << 16) | ((uint32_t)p[3] << 24);
}
static inline uint64_t sb_get_u64(const uint8_t *p) {
    return (uint64_t)sb_get_u32(p) | ((uint64_t)sb_get_u32(p + 4) << 32);
}
/* IEEE 754 floats through their bit patterns (memcpy: no aliasing trouble). */
static inline void sb_put_f64(uint8_t *p, double v) {
    uint64_t u;
    memcpy(&u, &v, 8);
    sb_put_u64(p, u);
}
static inline double sb_get_f64(const uint8_t *p) {
    uint64_t u = sb_get_u64(p);
    double v;
    memcpy(&v, &u, 8);
    return v;
}
static inline void sb_put_f32(uint8_t *p, float v) {
    uint32_t u;
    memcpy(&u, &v, 4);
    sb_put_u32(p, u);
}
static inline float sb_get_f32(const uint8_t *p) {
    uint32_t u = sb_get_u32(p);
    float v;
    memcpy(&v, &u, 4);
    return v;
}

static inline void sb_put_header(uint8_t *b, uint8_t kind, uint8_t flags, uint32_t session,
                                 uint32_t seq, double time, uint16_t count) {
    memset(b, 0, SB_HEADER_LEN);
    b[0] = 'S';
    b[1] = 'O';
    b[2] = 'M';
    b[3] = 'A';
    b[4] = SB_VERSION;
    b[5] = kind;
    b[6] = flags;
    sb_put_u32(b + 8, session);
    sb_put_u32(b + 12, seq);
    sb_put_f64(b + 16, time);
    sb_put_u16(b + 24, count);
}

static inline size_t sb_finish(uint8_t *b, size_t payload_len) {
    size_t n = SB_HEADER_LEN + payload_len;
    sb_put_u32(b + n, sb_crc32(b, n));
    return n + SB_TRAILER_LEN;
}

/* A vector packet (sensors; motors) of n float values, sent as f32, or as f64 with
 * SB_FLAG_F64 in flags. Returns its length, or 0 when cap is too small. */
static inline size_t sb_encode_values(uint8_t *buf, size_t cap, uint8_t kind, uint8_t flags,
                                      uint32_t session, uint32_t seq, double time,
                                      const float *values, uint16_t n) {
    size_t w = (flags & SB_FLAG_F64) ? 8 : 4, i;
    if (cap < SB_HEADER_LEN + w * n + SB_TRAILER_LEN) return 0;
    sb_put_header(buf, kind, flags, session, seq, time, n);
    for (i = 0; i < n; i++) {
        if (w == 8)
            sb_put_f64(buf + SB_HEADER_LEN + 8 * i, values[i]);
        else
            sb_put_f32(buf + SB_HEADER_LEN + 4 * i, values[i]);
    }
    return sb_finish(buf, w * n);
}

/* A packet of n payload bytes (param, or none for heartbeat and bye). */
static inline size_t sb_encode_bytes(uint8_t *buf, size_t cap, uint8_t kind, uint8_t flags,
                                     uint32_t session, uint32_t seq, double time,
                                     const uint8_t *bytes, uint16_t n) {
    if (cap < SB_HEADER_LEN + (size_t)n + SB_TRAILER_LEN) return 0;
    sb_put_header(buf, kind, flags, session, seq, time, n);
    if (n) memcpy(buf + SB_HEADER_LEN, bytes, n);
    return sb_finish(buf, n);
}

/* A hello (docs/protocol.md §4): n_s sensors with ranges lo[i]..hi[i], n_m motors, no probes;
 * names holds the n_s + n_m channel names, sensors first. flags: SB_FLAG_F64 for f64 values,
 * SB_FLAG_LOCKSTEP if the robot waits for each answer. */
static inline size_t sb_encode_hello(uint8_t *buf, size_t cap, uint8_t flags, uint32_t session,
                                     double control_hz, uint16_t n_s, const float *lo,
                                     const float *hi, uint16_t n_m, const char *const *names) {
    size_t at = SB_HEADER_LEN, i, len;
    if (cap < SB_HEADER_LEN + 16 + 16 * (size_t)n_s + SB_TRAILER_LEN) return 0;
    sb_put_u16(buf + at, n_s);
    sb_put_u16(buf + at + 2, n_m);
    sb_put_u16(buf + at + 4, 0);
    sb_put_u16(buf + at + 6, 0);
    sb_put_f64(buf + at + 8, control_hz);
    at += 16;
    for (i = 0; i < n_s; i++, at += 16) {
        sb_put_f64(buf + at, lo[i]);
        sb_put_f64(buf + at + 8, hi[i]);
    }
    for (i = 0; i < (size_t)n_s + n_m; i++) {
        len = strlen(names[i]);
        if (at + len + 1 + SB_TRAILER_LEN > cap) return 0;
        if (i) buf[at++] = '\n';
        memcpy(buf + at, names[i], len);
        at += len;
    }
    len = at - SB_HEADER_LEN;
    if (len > 0xFFFF) return 0;
    /* The header goes in last: the payload is already in place. */
    {
        uint8_t head[SB_HEADER_LEN];
        sb_put_header(head, SB_HELLO, flags, session, 0, 0.0, (uint16_t)len);
        memcpy(buf, head, SB_HEADER_LEN);
    }
    return sb_finish(buf, len);
}

/* Decodes one datagram; on SB_OK, *payload points into buf. */
static inline int sb_decode(const uint8_t *buf, size_t len, sb_header *h,
                            const uint8_t **payload) {
    size_t plen;
    if (len < SB_HEADER_LEN + SB_TRAILER_LEN) return SB_E_SHORT;
    if (buf[0] != 'S' || buf[1] != 'O' || buf[2] != 'M' || buf[3] != 'A') return SB_E_MAGIC;
    if (buf[4] != SB_VERSION) return SB_E_VERSION;
    if (buf[5] < SB_HELLO || buf[5] > SB_ACK) return SB_E_KIND;
    h->kind = buf[5];
    h->flags = buf[6];
    h->session = sb_get_u32(buf + 8);
    h->seq = sb_get_u32(buf + 12);
    h->time = sb_get_f64(buf + 16);
    h->count = sb_get_u16(buf + 24);
    if (h->kind == SB_SENSORS || h->kind == SB_MOTORS)
        plen = (size_t)h->count * ((h->flags & SB_FLAG_F64) ? 8 : 4);
    else
        plen = h->count;
    if (len != SB_HEADER_LEN + plen + SB_TRAILER_LEN) return SB_E_LENGTH;
    if (sb_crc32(buf, SB_HEADER_LEN + plen) != sb_get_u32(buf + SB_HEADER_LEN + plen))
        return SB_E_CHECKSUM;
    if ((h->kind == SB_HEARTBEAT || h->kind == SB_BYE) && plen) return SB_E_LAYOUT;
    *payload = buf + SB_HEADER_LEN;
    return SB_OK;
}

/* Value i of a vector packet. */
static inline double sb_value(const sb_header *h, const uint8_t *payload, size_t i) {
    return (h->flags & SB_FLAG_F64) ? sb_get_f64(payload + 8 * i) : sb_get_f32(payload + 4 * i);
}

#endif /* SOMALAB_BRIDGE_H */

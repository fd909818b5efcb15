/*
 * A robot in C against `somalab serve` (docs/protocol.md §7): two damped servo-oscillators,
 *   q'' = w^2 (y - q) - gamma q' ,  w = 2 pi 1 Hz, gamma = 2 1/s,
 * kicked at the start, sensed as x_i = q_i plus Gaussian noise of 1e-4 (as somalab's wiring adds),
 * driven by the motor commands y_i, at 100 Hz in lock-step. The plant is the `oscillators` body of somalab (docs/model/dep.md §9.2), written
 * here the way a microcontroller would: fixed buffers, f32 on the wire, no heap.
 *
 *   cc -std=c99 -Wall -Wextra -O2 -o example_robot example_robot.c
 *   ./example_robot 127.0.0.1 9870 6000
 */
#define _POSIX_C_SOURCE 200112L
#include <arpa/inet.h>
#include <netinet/in.h>
#include <stdio.h>
#include <stdlib.h>
#include <sys/select.h>
#include <sys/socket.h>
#include <sys/time.h>
#include <time.h>
#include <unistd.h>

#include "somalab_bridge.h"

#define N 2
#define HZ 100.0
#define SUBSTEPS 10

/* Approximately standard normal: the sum of 12 uniforms from a 32-bit LCG, minus 6. */
static double noise(uint32_t *state) {
    double sum = 0.0;
    int i;
    for (i = 0; i < 12; i++) {
        *state = *state * 1664525u + 1013904223u;
        sum += (*state >> 8) / 16777216.0;
    }
    return sum - 6.0;
}

static int wait_readable(int fd, int ms) {
    fd_set set;
    struct timeval tv;
    FD_ZERO(&set);
    FD_SET(fd, &set);
    tv.tv_sec = ms / 1000;
    tv.tv_usec = (ms % 1000) * 1000;
    return select(fd + 1, &set, NULL, NULL, &tv) > 0;
}

int main(int argc, char **argv) {
    static const char *const names[2 * N] = {"x0", "x1", "y0", "y1"};
    const float lo[N] = {-2.0f, -2.0f}, hi[N] = {2.0f, 2.0f};
    const double w2 = (2.0 * 3.14159265358979323846) * (2.0 * 3.14159265358979323846);
    const double gamma = 2.0, dt = 1.0 / HZ, h = dt / SUBSTEPS;
    double q[N] = {0.0, 0.0}, qd[N] = {0.0, 0.0}, y[N] = {0.0, 0.0}, sum_y2 = 0.0;
    uint8_t out[512], in[512];
    struct sockaddr_in brain;
    const double kick[N] = {14.0, -9.0}; /* 1/s^2 for the first 0.1 s */
    uint32_t session, k, ticks, rng = 12345u;
    long retries = 0, malformed = 0;
    int fd, i, s, tries;
    sb_header hd;
    const uint8_t *payload;

    if (argc != 4) {
        fprintf(stderr, "usage: %s HOST PORT TICKS\n", argv[0]);
        return 2;
    }
    ticks = (uint32_t)strtoul(argv[3], NULL, 10);
    memset(&brain, 0, sizeof brain);
    brain.sin_family = AF_INET;
    brain.sin_port = htons((uint16_t)atoi(argv[2]));
    if (inet_pton(AF_INET, argv[1], &brain.sin_addr) != 1) {
        fprintf(stderr, "bad address %s\n", argv[1]);
        return 2;
    }
    fd = socket(AF_INET, SOCK_DGRAM, 0);
    if (fd < 0 || connect(fd, (struct sockaddr *)&brain, sizeof brain) != 0) {
        perror("socket");
        return 1;
    }
    session = (uint32_t)time(NULL) ^ ((uint32_t)getpid() << 16);
    if (!session) session = 1;

    /* Hello until the brain answers. */
    for (tries = 0;; tries++) {
        size_t n = sb_encode_hello(out, sizeof out, SB_FLAG_LOCKSTEP, session, HZ, N, lo, hi, N,
                                   names);
        if (tries > 100) {
            fprintf(stderr, "no brain answered\n");
            return 1;
        }
        send(fd, out, n, 0);
        if (wait_readable(fd, 100)) {
            ssize_t m = recv(fd, in, sizeof in, 0);
            if (m > 0 && sb_decode(in, (size_t)m, &hd, &payload) == SB_OK && hd.kind == SB_ACK) {
                if (hd.count >= 2 && payload[0] == 'o' && payload[1] == 'k') break;
                fprintf(stderr, "refused: %.*s\n", (int)hd.count, (const char *)payload);
                return 1;
            }
        }
    }

    for (k = 0; k < ticks; k++) {
        float x[N];
        size_t n;
        for (i = 0; i < N; i++) x[i] = (float)(q[i] + 1e-4 * noise(&rng));
        n = sb_encode_values(out, sizeof out, SB_SENSORS, 0, session, k, k * dt, x, N);
        send(fd, out, n, 0);
        for (;;) {
            ssize_t m;
            if (!wait_readable(fd, 50)) {
                retries++;
                send(fd, out, n, 0);
                continue;
            }
            m = recv(fd, in, sizeof in, 0);
            if (m <= 0) continue;
            s = sb_decode(in, (size_t)m, &hd, &payload);
            if (s != SB_OK) {
                malformed++;
                continue;
            }
            if (hd.kind == SB_HELLO) { /* the brain restarted: introduce ourselves again */
                size_t hn = sb_encode_hello(in, sizeof in, SB_FLAG_LOCKSTEP, session, HZ, N, lo,
                                            hi, N, names);
                send(fd, in, hn, 0);
                continue;
            }
            if (hd.kind == SB_MOTORS && hd.seq == k && hd.count == N) break;
        }
        for (i = 0; i < N; i++) {
            double v = sb_value(&hd, payload, i);
            y[i] = v > 1.0 ? 1.0 : (v < -1.0 ? -1.0 : v);
            sum_y2 += y[i] * y[i];
        }
        for (s = 0; s < SUBSTEPS; s++) {
            double a[N];
            double t = k * dt + s * h;
            for (i = 0; i < N; i++) {
                a[i] = w2 * (y[i] - q[i]) - gamma * qd[i];
                if (t < 0.1) a[i] += kick[i];
            }
            for (i = 0; i < N; i++) {
                qd[i] += h * a[i];
                q[i] += h * qd[i];
            }
        }
    }
    for (tries = 0; tries < 5; tries++) {
        size_t n = sb_encode_bytes(out, sizeof out, SB_BYE, 0, session, ticks, ticks * dt, NULL, 0);
        send(fd, out, n, 0);
        if (wait_readable(fd, 100)) {
            ssize_t m = recv(fd, in, sizeof in, 0);
            if (m > 0 && sb_decode(in, (size_t)m, &hd, &payload) == SB_OK && hd.kind == SB_ACK)
                break;
        }
    }
    printf("ticks %u retries %ld malformed %ld motor_mean_square %.6f\n", ticks, retries,
           malformed, ticks ? sum_y2 / (N * (double)ticks) : 0.0);
    close(fd);
    return 0;
}

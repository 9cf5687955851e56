/*
 * Baseline of the step-cost benchmark (tests/benchmarks/bench_export_c.py): the least a firmware
 * engineer would write by hand for a joint loop with strain damping -- a PID on theta_d - theta plus
 * one or two DF2T biquads on the strain, float, no safety tests, no deflection map, no gravity term.
 *
 *   hand_pid_biquad VECTORS.csv N_BIQUADS   (N_BIQUADS 1 or 2; 0: parse only)
 *
 * Compiled with the same flags as the runtime (-std=c99 -O2); callgrind counts `hand_step`.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef struct {
    float kp, ki_T, kd_T, ks, e_prev, a;
    float s[2][5];
    float z[2][2];
    int n;
} hand_ctrl;

#if defined(__GNUC__)
__attribute__((noinline))
#endif
float hand_step(hand_ctrl *c, float theta_d, float theta, float strain)
{
    float x = strain;
    int i;
    const float e = theta_d - theta;
    for (i = 0; i < c->n; ++i) {
        const float *s = c->s[i];
        const float y = s[0] * x + c->z[i][0];
        c->z[i][0] = s[1] * x + s[3] * y + c->z[i][1];
        c->z[i][1] = s[2] * x + s[4] * y;
        x = y;
    }
    c->a += c->ki_T * e;
    {
        const float tau = c->kp * e + c->a + c->kd_T * (e - c->e_prev) + c->ks * x;
        c->e_prev = e;
        return tau;
    }
}

int main(int argc, char **argv)
{
    static char line[8192];
    hand_ctrl c = {30.0f, 0.02f, 1500.0f, -0.45f, 0.0f, 0.0f,
                   {{0.03f, 0.0f, -0.03f, 1.9f, -0.94f}, {0.03f, 0.0f, -0.03f, 1.9f, -0.94f}},
                   {{0.0f, 0.0f}, {0.0f, 0.0f}}, 1};
    double checksum = 0.0;
    int header = 0;
    FILE *in;
    if (argc < 3) {
        fprintf(stderr, "usage: hand_pid_biquad VECTORS.csv N_BIQUADS\n");
        return 2;
    }
    c.n = atoi(argv[2]);
    in = fopen(argv[1], "r");
    if (in == NULL) {
        return 2;
    }
    while (fgets(line, (int)sizeof line, in) != NULL) {
        char *p = line, *end;
        double thd, th, eps;
        if (line[0] == '#' || !header) {
            header |= line[0] != '#';
            continue;
        }
        (void)strtod(p, &end); p = end + 1;
        thd = strtod(p, &end); p = end + 1;
        th = strtod(p, &end); p = end + 1;
        eps = strtod(p, &end);
        if (c.n > 0) {
            checksum += (double)hand_step(&c, (float)thd, (float)th, (float)eps);
        }
    }
    fclose(in);
    printf("checksum %.17g\n", checksum);
    return 0;
}

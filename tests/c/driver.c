/*
 * Test driver for the fltune C runtime: reads a test-vector CSV written by
 * `fltune export --test-vectors` (or fltune.export.vectors.render_csv), steps the C controller on
 * its inputs and writes the same columns computed by C.
 *
 *   driver VECTORS.csv OUT.csv          run
 *   driver VECTORS.csv OUT.csv --skip   parse and write only, no fltune_step (callgrind baseline)
 *   ... --quiet                         write only a checksum line (benchmarks)
 *   driver --sizeof                     print sizeof(fltune_controller) sizeof(fltune_params)
 *
 * Compiled in the tests with -std=c99 -Wall -Wextra -Werror -pedantic (-Wdouble-promotion for
 * float), as C++ and under -fsanitize=address,undefined.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fltune_controller.h"

static void put(FILE *out, double x, int last)
{
    fprintf(out, last ? "%.17g\n" : "%.17g,", x);
}

int main(int argc, char **argv)
{
    static char line[8192];
    fltune_controller c;
    double reset = 0.0;
    int skip = 0;
    int quiet = 0;
    int k;
    double checksum = 0.0;
    int have_header = 0;
    FILE *in;
    FILE *out;
    const char *prefix = "# reset_theta_rad=";
    const char *payload_prefix = "# payload_kg=";
    double payload = 0.0;
    int have_payload = 0;

    if (argc == 2 && strcmp(argv[1], "--sizeof") == 0) {
        printf("%lu %lu\n", (unsigned long)sizeof(fltune_controller), (unsigned long)sizeof(fltune_params));
        return 0;
    }
    if (argc < 3) {
        fprintf(stderr, "usage: driver VECTORS.csv OUT.csv [--skip]\n");
        return 2;
    }
    for (k = 3; k < argc; ++k) {
        skip |= strcmp(argv[k], "--skip") == 0;
        quiet |= strcmp(argv[k], "--quiet") == 0;
    }
    in = fopen(argv[1], "r");
    if (in == NULL) {
        fprintf(stderr, "cannot open %s\n", argv[1]);
        return 2;
    }
    out = fopen(argv[2], "w");
    if (out == NULL) {
        fclose(in);
        fprintf(stderr, "cannot open %s\n", argv[2]);
        return 2;
    }
    fltune_init(&c, &FLTUNE_PARAMS);
    while (fgets(line, (int)sizeof line, in) != NULL) {
        double t, thd, th, eps;
        char *p = line;
        char *end;
        fltune_real tau;
        if (line[0] == '#') {
            if (strncmp(line, prefix, strlen(prefix)) == 0) {
                reset = strtod(line + strlen(prefix), NULL);
            }
            if (strncmp(line, payload_prefix, strlen(payload_prefix)) == 0) {
                payload = strtod(line + strlen(payload_prefix), NULL);
                have_payload = 1;
            }
            continue;
        }
        if (!have_header) {
            have_header = 1;
            fltune_reset(&c, (fltune_real)reset);
            if (have_payload) {
                (void)fltune_set_payload(&c, (fltune_real)payload);
            }
            fprintf(out, "%s", line);
            continue;
        }
        t = strtod(p, &end); p = end + 1;
        thd = strtod(p, &end); p = end + 1;
        th = strtod(p, &end); p = end + 1;
        eps = strtod(p, &end);
        if (skip) {
            tau = (fltune_real)(thd + th + eps);
        } else {
            tau = fltune_step(&c, (fltune_real)thd, (fltune_real)th, (fltune_real)eps);
        }
        if (quiet) {
            checksum += (double)tau;
            continue;
        }
        put(out, t, 0);
        put(out, thd, 0);
        put(out, th, 0);
        put(out, eps, 0);
        put(out, (double)tau, 0);
        put(out, (double)fltune_proxy_angle(&c), 0);
        put(out, (double)fltune_proxy_velocity(&c), 0);
        put(out, (double)fltune_sliding_velocity(&c), 0);
        put(out, (double)fltune_coupling_error(&c), 0);
        put(out, (double)fltune_integral(&c), 0);
        put(out, (double)fltune_v_c(&c), 0);
        put(out, (double)fltune_theta_d_compensated(&c), 0);
        put(out, (double)fltune_torque_star(&c), 0);
        put(out, (double)fltune_torque_vb(&c), 0);
        put(out, (double)fltune_torque_gc(&c), 0);
        put(out, (double)fltune_torque_unclamped(&c), 0);
        fprintf(out, "%d,%d,%u,%u\n", fltune_saturated(&c), fltune_actuator_saturated(&c),
                fltune_fault_flags(&c), fltune_fault_now(&c));
    }
    if (quiet) {
        fprintf(out, "checksum %.17g\n", checksum);
    }
    fclose(in);
    fclose(out);
    return 0;
}

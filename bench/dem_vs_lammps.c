/* dem_vs_lammps — the kernel side of bench/dem_vs_lammps.sh: reads a
 * bonded spring network written by bench/dem_vs_lammps.py (discs of mass 1
 * and radius 1 at reference positions, their displaced start positions,
 * bonds of rest length 2), runs it with the DEM kernel (normal springs
 * only: ks = 0, no damping: LAMMPS's harmonic bonds) and writes the
 * positions every `dump_every` steps, then the loop's bond-steps/s.
 *
 * Usage: dem_vs_lammps NETWORK_FILE DUMP_FILE
 * Input:  n_atoms n_bonds h steps dump_every kn
 *         n_atoms lines "x0 y0 x y", n_bonds lines "i j" (0-based)
 * Output: per dump "step S" then n_atoms lines "x y" (%.17g). */
#define _POSIX_C_SOURCE 199309L
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include "dem_kernel.h"

static double now_s(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static void dump(FILE *f, const dem_system *s, long step)
{
    fprintf(f, "step %ld\n", step);
    for (size_t b = 0; b < s->n_bodies; b++)
        fprintf(f, "%.17g %.17g\n", s->x[b], s->y[b]);
}

int main(int argc, char **argv)
{
    if (argc != 3) {
        fprintf(stderr, "usage: %s NETWORK_FILE DUMP_FILE\n", argv[0]);
        return 2;
    }
    FILE *in = fopen(argv[1], "r");
    if (!in) {
        perror(argv[1]);
        return 1;
    }
    size_t na, nb;
    long steps, every;
    double h, kn;
    if (fscanf(in, "%zu %zu %lf %ld %ld %lf", &na, &nb, &h, &steps, &every, &kn) != 6 || every <= 0) {
        fprintf(stderr, "%s: bad header\n", argv[1]);
        return 1;
    }
    dem_system *s = dem_create();
    dem_bond_props p = {.kn = kn};
    dem_add_props(s, &p);
    double *start = malloc(2 * na * sizeof *start);
    for (size_t a = 0; a < na; a++) {
        double x0, y0;
        if (fscanf(in, "%lf %lf %lf %lf", &x0, &y0, &start[2 * a], &start[2 * a + 1]) != 4 ||
            dem_add_disc(s, x0, y0, 1.0, 1.0 / 3.14159265358979323846) != (long)a) {
            fprintf(stderr, "%s: bad atom %zu\n", argv[1], a);
            return 1;
        }
    }
    for (size_t k = 0; k < nb; k++) {
        size_t i, j;
        if (fscanf(in, "%zu %zu", &i, &j) != 2 || dem_add_bond(s, i, j, 0) != (long)k) {
            fprintf(stderr, "%s: bad bond %zu\n", argv[1], k);
            return 1;
        }
    }
    fclose(in);
    /* rest gaps are those of the reference lattice; now displace */
    for (size_t a = 0; a < na; a++) {
        s->x[a] = s->px[a] = start[2 * a];
        s->y[a] = s->py[a] = start[2 * a + 1];
    }
    free(start);
    if (dem_finalize(s)) {
        fprintf(stderr, "finalize failed\n");
        return 1;
    }
    FILE *out = fopen(argv[2], "w");
    if (!out) {
        perror(argv[2]);
        return 1;
    }
    dump(out, s, 0);
    double loop = 0.0;
    for (long n = 1; n <= steps; n++) {
        double t0 = now_s();
        dem_step(s, h, NULL);
        loop += now_s() - t0;
        if (n % every == 0)
            dump(out, s, n);
    }
    fclose(out);
    printf("kernel: %zu atoms, %zu bonds, %ld steps, loop %.4f s, %.4g bond-steps/s\n", na, nb, steps, loop,
           (double)nb * (double)steps / loop);
    dem_free(s);
    return 0;
}

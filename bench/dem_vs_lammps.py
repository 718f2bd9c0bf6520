#!/usr/bin/env python3
"""The same bonded spring network in LAMMPS and in cardem's DEM kernel.

A triangular patch of nx x ny discs (mass 1, radius 1, spacing 2), every
nearest-neighbour pair bonded by a linear spring kn (LAMMPS: bond_style
harmonic with K = kn/2, r0 = 2, since E = K (r - r0)^2), all atoms displaced
by a seeded uniform random vector of amplitude `amp`, zero velocity; fix nve
(velocity Verlet) against dem_step with ks = 0 and no damping, the same
step h. Compares the positions at every dump and prints the bond-steps per
second of both runs (LAMMPS: its loop time, and its Bond section alone).

Exit status: 0 agreement within the tolerance, 1 disagreement, 77 no lmp.
"""
import argparse
import os
import re
import shutil
import subprocess
import sys
import tempfile

import numpy as np


def lattice(nx, ny):
    idx = {}
    xy = []
    for j in range(ny):
        for i in range(nx):
            idx[(i, j)] = len(xy)
            xy.append((2.0 * i + (j % 2), np.sqrt(3.0) * j))
    bonds = []
    for j in range(ny):
        for i in range(nx):
            a = idx[(i, j)]
            up = [(i - 1, j + 1), (i, j + 1)] if j % 2 == 0 else [(i, j + 1), (i + 1, j + 1)]
            for nb in [(i + 1, j)] + up:
                if nb in idx:
                    bonds.append((a, idx[nb]))
    return np.array(xy), bonds


def write_inputs(d, xy, start, bonds, a):
    n = len(xy)
    lo, hi = start.min(axis=0) - 10.0, start.max(axis=0) + 10.0
    with open(os.path.join(d, "network.data"), "w") as f:
        f.write("dem_vs_lammps network\n\n%d atoms\n%d bonds\n1 atom types\n1 bond types\n\n" % (n, len(bonds)))
        f.write("%.17g %.17g xlo xhi\n%.17g %.17g ylo yhi\n-0.5 0.5 zlo zhi\n\nAtoms # bond\n\n"
                % (lo[0], hi[0], lo[1], hi[1]))
        for k, (x, y) in enumerate(start):
            f.write("%d 1 1 %.17g %.17g 0.0\n" % (k + 1, x, y))
        f.write("\nBonds\n\n")
        for k, (i, j) in enumerate(bonds):
            f.write("%d 1 %d %d\n" % (k + 1, i + 1, j + 1))
    with open(os.path.join(d, "in.network"), "w") as f:
        f.write(f"""units lj
dimension 2
atom_style bond
boundary f f p
read_data network.data
mass 1 1.0
# no pair forces: a zero pair style only so that LAMMPS builds its lists
pair_style zero 1.0
pair_coeff * *
bond_style harmonic
bond_coeff 1 {0.5 * a.kn:.17g} 2.0
special_bonds lj 1 1 1
neighbor 0.3 bin
comm_modify cutoff 3.0
fix 1 all nve
fix 2 all enforce2d
timestep {a.h:.17g}
dump d all custom {a.dump_every} dump.lammps id x y
dump_modify d sort id format float %.17g
thermo {a.steps}
run {a.steps}
""")
    with open(os.path.join(d, "network.txt"), "w") as f:
        f.write("%d %d %.17g %d %d %.17g\n" % (n, len(bonds), a.h, a.steps, a.dump_every, a.kn))
        for (x0, y0), (x, y) in zip(xy, start):
            f.write("%.17g %.17g %.17g %.17g\n" % (x0, y0, x, y))
        for i, j in bonds:
            f.write("%d %d\n" % (i, j))


def read_lammps_dump(path, n):
    frames = {}
    with open(path) as f:
        lines = f.read().split("\n")
    k = 0
    while k < len(lines):
        if lines[k].startswith("ITEM: TIMESTEP"):
            step = int(lines[k + 1])
            k += 9  # TIMESTEP, step, NUMBER, n, BOX, 3 bounds, ATOMS header
            arr = np.array([[float(v) for v in lines[k + m].split()[1:3]] for m in range(n)])
            frames[step] = arr
            k += n
        else:
            k += 1
    return frames


def read_kernel_dump(path, n):
    frames = {}
    with open(path) as f:
        lines = f.read().split("\n")
    k = 0
    while k < len(lines):
        if lines[k].startswith("step "):
            step = int(lines[k].split()[1])
            frames[step] = np.array([[float(v) for v in lines[k + 1 + m].split()] for m in range(n)])
            k += n + 1
        else:
            k += 1
    return frames


def main():
    p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--kernel", required=True, help="the dem_vs_lammps executable (build/bench/dem_vs_lammps)")
    p.add_argument("--lmp", default="lmp")
    p.add_argument("--nx", type=int, default=16)
    p.add_argument("--ny", type=int, default=14)
    p.add_argument("--steps", type=int, default=2000)
    p.add_argument("--dump-every", type=int, default=100)
    p.add_argument("--h", type=float, default=0.05, help="time step (fastest mode omega h ~ 0.17)")
    p.add_argument("--kn", type=float, default=1.0)
    p.add_argument("--amp", type=float, default=0.01, help="initial displacement amplitude (spacing 2)")
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--tol", type=float, default=1e-9,
                   help="largest position difference allowed, relative to amp")
    p.add_argument("--keep", help="keep the run's files in this directory")
    a = p.parse_args()
    lmp = shutil.which(a.lmp)
    if not lmp:
        print("dem_vs_lammps: SKIP: LAMMPS (%s) is not installed (apt-get install lammps)" % a.lmp)
        return 77
    xy, bonds = lattice(a.nx, a.ny)
    rng = np.random.default_rng(a.seed)
    start = xy + a.amp * rng.uniform(-1.0, 1.0, xy.shape)
    d = a.keep or tempfile.mkdtemp(prefix="dem_vs_lammps.")
    os.makedirs(d, exist_ok=True)
    write_inputs(d, xy, start, bonds, a)
    env = dict(os.environ, OMP_NUM_THREADS="1")
    r = subprocess.run([lmp, "-in", "in.network", "-log", "log.lammps", "-screen", "none"], cwd=d, env=env)
    if r.returncode:
        print("dem_vs_lammps: lmp failed (%d); see %s/log.lammps" % (r.returncode, d))
        return 1
    kr = subprocess.run([a.kernel, os.path.join(d, "network.txt"), os.path.join(d, "dump.kernel")],
                        capture_output=True, text=True)
    if kr.returncode:
        print(kr.stdout + kr.stderr)
        return 1
    log = open(os.path.join(d, "log.lammps")).read()
    loop = float(re.search(r"Loop time of ([0-9.eE+-]+) on", log).group(1))
    bond_t = float(re.search(r"^Bond\s*\|\s*([0-9.eE+-]+)", log, re.M).group(1))
    n, nb = len(xy), len(bonds)
    fl, fk = read_lammps_dump(os.path.join(d, "dump.lammps"), n), read_kernel_dump(os.path.join(d, "dump.kernel"), n)
    steps = sorted(set(fl) & set(fk))
    worst, worst_step = 0.0, 0
    for s in steps:
        diff = np.max(np.hypot(*(fl[s] - fk[s]).T))
        if diff > worst:
            worst, worst_step = diff, s
    moved = np.max(np.hypot(*(fl[steps[-1]] - start).T))
    print("network: %d atoms, %d bonds, h %g, %d steps, kn %g, displacement amplitude %g, %d dumps compared"
          % (n, nb, a.h, a.steps, a.kn, a.amp, len(steps)))
    print("largest |r_kernel - r_lammps| = %.3g (%.3g of the amplitude) at step %d; atoms moved up to %.3g"
          % (worst, worst / a.amp, worst_step, moved))
    print("lammps: loop %.4f s, %.4g bond-steps/s (Bond section alone %.4f s, %.4g bond-steps/s)"
          % (loop, nb * a.steps / loop, bond_t, nb * a.steps / bond_t if bond_t > 0 else float("inf")))
    print(kr.stdout.strip())
    ok = len(steps) == a.steps // a.dump_every + 1 and worst <= a.tol * a.amp
    print("dem_vs_lammps: %s (tolerance %.3g of the amplitude)" % ("agree" if ok else "DISAGREE", a.tol))
    if not a.keep:
        shutil.rmtree(d)
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())

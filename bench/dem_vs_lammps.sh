#!/usr/bin/env bash
# The same bonded spring network in LAMMPS (harmonic bonds, fix nve) and in
# cardem's DEM kernel (ks = 0, no damping): trajectories compared, bond-steps
# per second of both printed. Exit 77 (skip) when lmp is not installed.
# Usage: bash bench/dem_vs_lammps.sh [--kernel EXE] [--nx N --ny N --steps S ...]
#        (options: /usr/bin/python3 bench/dem_vs_lammps.py --help)
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
args=("$@")
case " $* " in
  *" --kernel "*) ;;
  *) cmake --build "$root/build" --target dem_vs_lammps >/dev/null
     args=(--kernel "$root/build/bench/dem_vs_lammps" "${args[@]}") ;;
esac
exec /usr/bin/python3 "$root/bench/dem_vs_lammps.py" "${args[@]}"

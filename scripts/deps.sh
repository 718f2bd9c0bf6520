#!/usr/bin/env bash
# Install the Debian packages cardem needs, only those missing.
# Usage: bash scripts/deps.sh [--test]   (as root, or with sudo available)
#   --test  also what only the tests use: ParaView's pvpython, which opens the
#           XDMF sidecars in ctest scripts_figures (about 440 MB, 2 min), and
#           LAMMPS's lmp, the peer code of ctest dem_vs_lammps (22 s here;
#           without it that test skips)
# libopenblas0-pthread: Debian's alternatives then give CHOLMOD (the implicit
# mechanics' factor) OpenBLAS instead of the reference BLAS, 3x faster at
# full size (docs/performance.md, "Implicit mechanics").
# python3-sympy, python3-lxml: cardem-modelgen's symbolic analysis of a model and its CellML import
# (python/cardem/modelgen, docs/model-format.md).
set -euo pipefail
pkgs=(gcc make cmake pkg-config libyaml-dev libgsl-dev libhdf5-dev check
      python3 python3-numpy python3-h5py python3-matplotlib python3-scipy python3-yaml git libsuitesparse-dev
      libopenblas0-pthread python3-sympy python3-lxml)
[ "${1:-}" = "--test" ] && pkgs+=(paraview python3-paraview lammps)
missing=()
for p in "${pkgs[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "cardem: installing Debian packages: ${missing[*]}" >&2
  sudo=""
  [ "$(id -u)" -eq 0 ] || sudo="sudo"
  export DEBIAN_FRONTEND=noninteractive
  $sudo apt-get update -qq
  $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi

#!/usr/bin/env bash
# Installs every Debian package that fovea's build, tests, demo and benchmarks use.
# Idempotent: when everything is present it prints nothing and touches nothing.
set -euo pipefail

packages=(
  # toolchain
  build-essential cmake ninja-build pkg-config git
  # product card
  libboost-dev libzstd-dev libglfw3-dev libopenimageio-dev openimageio-tools libgeographiclib-dev
  # volume formats: NIfTI-1/2 (nifticlib) and NRRD (Teem); zlib for gzip
  libnifti2-dev libteem-dev zlib1g-dev
  # DICOM series (GDCM); the tests' independent writers of DICOM and MetaImage from a NIfTI
  # (plastimatch), of edited tags (DCMTK's dcmodify) and of compressed syntaxes (gdcmconv)
  libgdcm-dev plastimatch dcmtk libgdcm-tools
  # command lines and JSON
  libcli11-dev nlohmann-json3-dev
  # TLS for the sessions (OpenSSL; the openssl tool makes the tests' throwaway certificates)
  libssl-dev openssl
  # content hashes for the preprocessing cache keys
  libxxhash-dev
  # tests and benchmarks (VolPack: the shear-warp peer of the render benchmark; gnuplot: its plots)
  libgtest-dev libgmock-dev libbenchmark-dev libvolpack1-dev gnuplot-nox
  # later modules: maps (Cairo, GEOS judge), interactive client (ImGui), headless X
  libcairo2-dev libpng-dev libgeos-dev libimgui-dev libstb-dev xvfb xauth
  # a sans font for the text Cairo draws (picture annotations), found through fontconfig
  fonts-dejavu-core
  # OpenGL for the window: Mesa's software renderer runs it without a GPU (and under Xvfb)
  libgl-dev libgl1-mesa-dri libglx-mesa0
)
# us-atlas comes through `npm pack`; npm ships with the machine's nodejs package here, and
# Debian's own npm package conflicts with it, so it is only added when no npm exists at all.
command -v npm >/dev/null 2>&1 || packages+=(npm)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done
[ ${#missing[@]} -eq 0 ] && exit 0

echo "setup-deps: installing ${missing[*]}"
SUDO=""
[ "$(id -u)" -ne 0 ] && SUDO="sudo"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null

#!/usr/bin/env bash
# Puts the real data sets into datasets/ (ignored by git), laid flat, cached: a file already
# there is not fetched again. Sources are packages only (../shared/DATA.md):
#   Debian mricron-data    -> ch2.nii.gz and the other MRIcron templates (NIfTI)
#   Debian libvolpack1-dev -> brainsmall.den (VolPack's MRI sample)
#   npm us-atlas 3.0.1     -> counties-10m.json, states-10m.json, nation-10m.json (TopoJSON)
set -euo pipefail

root=$(cd "$(dirname "$0")/.." && pwd)
dest="${FOVEA_DATASETS:-$root/datasets}"
mkdir -p "$dest"
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT

fetch_deb() {  # fetch_deb PACKAGE: downloads and unpacks a .deb into $work/PACKAGE
    local pkg=$1
    mkdir -p "$work/$pkg"
    if ! (cd "$work/$pkg" && apt-get download -qq "$pkg" >/dev/null 2>&1); then
        # The package lists may be missing on a fresh machine.
        [ "$(id -u)" -eq 0 ] && apt-get update -qq >/dev/null 2>&1 || true
        (cd "$work/$pkg" && apt-get download -qq "$pkg" >/dev/null) || {
            echo "fetch-datasets: cannot download Debian package $pkg" >&2
            return 1
        }
    fi
    dpkg-deb -x "$work/$pkg"/*.deb "$work/$pkg/root"
}

if [ ! -f "$dest/ch2.nii.gz" ]; then
    echo "fetch-datasets: mricron-data (Colin27 ch2 and templates)"
    fetch_deb mricron-data
    find "$work/mricron-data/root/usr/share/mricron/templates" -maxdepth 1 -type f \
        \( -name '*.nii' -o -name '*.nii.gz' \) -exec cp -n {} "$dest/" \;
fi

if [ ! -f "$dest/brainsmall.den" ]; then
    echo "fetch-datasets: libvolpack1-dev (brainsmall.den)"
    fetch_deb libvolpack1-dev
    src=$(find "$work/libvolpack1-dev/root" -name 'brainsmall.den*' | head -n 1)
    [ -n "$src" ] || { echo "fetch-datasets: brainsmall.den not found in libvolpack1-dev" >&2; exit 1; }
    case "$src" in
        *.gz) gunzip -c "$src" > "$dest/brainsmall.den" ;;
        *) cp "$src" "$dest/brainsmall.den" ;;
    esac
fi

if [ ! -f "$dest/counties-10m.json" ]; then
    echo "fetch-datasets: npm us-atlas@3.0.1 (TopoJSON)"
    (cd "$work" && npm pack --silent us-atlas@3.0.1 >/dev/null)
    tar xzf "$work"/us-atlas-3.0.1.tgz -C "$work"
    for f in counties-10m.json states-10m.json nation-10m.json; do
        cp "$work/package/$f" "$dest/$f"
    done
fi

for f in ch2.nii.gz brainsmall.den counties-10m.json; do
    [ -s "$dest/$f" ] || { echo "fetch-datasets: $dest/$f is missing after fetching" >&2; exit 1; }
done

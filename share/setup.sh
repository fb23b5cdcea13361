#!/usr/bin/env bash
# Installs the Debian 12 packages isopoint needs that are not installed yet. Idempotent: when all
# are present it changes nothing and asks apt nothing. Runs as root, or through sudo.
set -euo pipefail

packages=(
  build-essential cmake pkg-config
  libopenvdb-dev libboost-iostreams-dev   # VDB input (OpenVDB's headers need Boost, not pulled in)
  libtbb-dev                              # parallel CPU reference and field computation
  libglm-dev                              # vector math shared by core/ and gpu/
  libosmesa6-dev libegl-dev               # headless GL: OSMesa (default) and EGL surfaceless
  libglfw3-dev                            # desktop viewer window
  libimgui-dev                            # the viewer's control panel (Dear ImGui with its GLFW and GL3 backends)
  python3-glad                            # generates the GL 4.5 core loader at build time
  libopenimageio-dev                      # PNG and multi-channel EXR output
  fonts-dejavu-core                       # the text of the bench plot
  zlib1g-dev                              # gzip NRRD, .nii.gz, compressed MetaImage (streamed, bounded)
  libgdcm-dev                             # DICOM series (GDCM decodes the compressed transfer syntaxes)
  clang libclang-rt-14-dev                # the sanitizer build and the libFuzzer targets (share/sanitize.sh)
  libcli11-dev                            # command line
  libgtest-dev                            # tests
  xvfb xauth                              # viewer tests under a virtual display
)

missing=()
for p in "${packages[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "setup: all ${#packages[@]} packages are installed"
  exit 0
fi

echo "setup: installing ${missing[*]}"
as_root=()
if [ "$(id -u)" -ne 0 ]; then
  command -v sudo >/dev/null || { echo "setup: not root and no sudo; install: ${missing[*]}" >&2; exit 1; }
  as_root=(sudo)
fi
export DEBIAN_FRONTEND=noninteractive
"${as_root[@]}" apt-get update -qq
"${as_root[@]}" apt-get install -y -qq --no-install-recommends "${missing[@]}"

#!/bin/bash
# Installs the Debian packages Tessera needs to build, test and run its demo.
# Idempotent: asks dpkg which are missing and touches apt only when something is.
set -euo pipefail

PACKAGES=(
  cmake g++ python3 pkg-config
  khronos-api libgl-dev libegl-dev libx11-dev libosmesa6-dev libglm-dev
  libffi-dev libgtest-dev libzstd-dev libtomlplusplus-dev libpng-dev
  # The handshake's SHA-256/HMAC and the encrypted channel (net/src/crypto.cpp).
  libsodium-dev
  xvfb x11-utils mesa-utils glmark2-x11 apitrace piglit python3-pil clang-format
  # The program's window shows the picture over an XCB connection of the client's own
  # (spu/pack/window_show.cpp); glvnd's vendor ABI headers for the faker as a vendor library.
  libxcb1-dev libglvnd-core-dev
  # integration.gliv: a GTK2 GtkGLExt image viewer (its texture queries once crashed crserver).
  gliv
  # CMake's default generator; only a Recommends of cmake, which this script does not install.
  make
  # xwd for the demo's screenshot: x11-utils does not ship it.
  x11-apps
  # The software rasteriser behind Xvfb's GLX; named so a minimal image cannot lack it.
  libgl1-mesa-dri
  # integration.egl: glmark2's OpenGL ES 2 build and xscreensaver 6's GL hacks, which draw
  # through EGL on X11.
  glmark2-es2-x11 xscreensaver-gl
  # integration.vtk: a GL 3.2 core-profile scientific program (VTK 9 through GLX).
  python3-vtk9
  # integration.launch_ssh runs an sshd of its own on 127.0.0.2 (the service is not used).
  openssh-client openssh-server
)

is_installed() {
  [[ "$(dpkg-query -W -f='${Status}' "$1" 2>/dev/null || true)" == "install ok installed" ]]
}

missing=()
for pkg in "${PACKAGES[@]}"; do
  is_installed "$pkg" || missing+=("$pkg")
done

if ((${#missing[@]} == 0)); then
  echo "install-deps: all ${#PACKAGES[@]} packages already installed"
  exit 0
fi

echo "install-deps: missing: ${missing[*]}"
SUDO=()
if ((EUID != 0)); then
  if command -v sudo >/dev/null; then
    SUDO=(sudo env DEBIAN_FRONTEND=noninteractive)
  else
    echo "install-deps: not root and no sudo; install these yourself: ${missing[*]}" >&2
    exit 1
  fi
fi

export DEBIAN_FRONTEND=noninteractive
# CI has no stdin and may share the machine with an unattended apt run: wait for the
# lock rather than fail on it.
APT_OPTS=(-y -q -o DPkg::Lock::Timeout=600)
"${SUDO[@]}" apt-get "${APT_OPTS[@]}" update </dev/null
"${SUDO[@]}" apt-get "${APT_OPTS[@]}" install --no-install-recommends "${missing[@]}" </dev/null

still_missing=()
for pkg in "${missing[@]}"; do
  is_installed "$pkg" || still_missing+=("$pkg")
done
if ((${#still_missing[@]} != 0)); then
  echo "install-deps: still missing after apt-get: ${still_missing[*]}" >&2
  exit 1
fi
echo "install-deps: installed: ${missing[*]}"

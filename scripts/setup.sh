#!/usr/bin/env bash
# Installs, idempotently, every system package the project needs on Debian 12, and
# builds the merged static shaderc library. Fast (no apt) when everything is present.
set -euo pipefail

PKGS=(
  libvulkan1              # the Vulkan loader (ash loads it at run time)
  mesa-vulkan-drivers     # lavapipe, the CPU Vulkan driver used here and in CI
  vulkan-validationlayers # VK_LAYER_KHRONOS_validation, always on in tests
  libshaderc-dev          # static libshaderc_combined.a (shaderc's frontend)
  glslang-dev             # glslang static libraries that shaderc_combined lacks on Debian
  spirv-tools             # libSPIRV-Tools{,-opt}.a
  graphviz                # `dot`, to check the render graph's DOT export in tests
  xvfb                    # a virtual X display (`xvfb-run -a`) for the window/swapchain test
  xauth                   # xvfb-run needs it to authorise clients on that display
  x11-apps                # `xwd`: window tests read back what a window shows from the X server
  x11-utils               # `xprop`: window tests read the window manager's state of a window
  xdotool                 # window tests minimise and restore a window as a taskbar would
  jwm                     # a small EWMH window manager, so that minimising a window is real
  g++                     # nv-flip (the FLIP metric of the agreement tests) builds its C++ core
  chromium                # a headless browser for the driver report's page test
  qemu-user               # qemu-x86_64: lavapipe on an emulated CPU whose rsqrtps differs (gallery test)
)

missing=()
for p in "${PKGS[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -gt 0 ]; then
  echo "setup: installing ${missing[*]}" >&2
  SUDO=""; [ "$(id -u)" -eq 0 ] || SUDO="sudo"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}" >/dev/null
fi

# Debian's libshaderc_combined.a does not contain glslang and SPIRV-Tools. Merge them
# into one archive so shaderc-sys can link statically without building from source.
root=$(cd "$(dirname "$0")/.." && pwd)
out="$root/.cache/shaderc"
lib="$out/libshaderc_combined.a"
if [ ! -s "$lib" ]; then
  mkdir -p "$out"
  libdir=/usr/lib/x86_64-linux-gnu
  [ -d "$libdir" ] || libdir=/usr/lib
  {
    echo "CREATE $lib.tmp"
    for a in libshaderc_combined.a libglslang.a libMachineIndependent.a libGenericCodeGen.a \
             libOSDependent.a libOGLCompiler.a libSPIRV.a libSPIRV-Tools-opt.a libSPIRV-Tools.a; do
      f=$(find "$libdir" /usr/lib -name "$a" 2>/dev/null | head -n 1)
      if [ -n "$f" ]; then echo "ADDLIB $f"; else echo "setup: note: $a not found, skipped" >&2; fi
    done
    echo "SAVE"; echo "END"
  } | ar -M
  mv "$lib.tmp" "$lib"
  echo "setup: merged static shaderc at $lib" >&2
fi

# CPU Vulkan drivers (lavapipe 22 and 25, SwiftShader) and chromium's newer validation
# layer under .cache/drivers (drivers.tsv, layers.tsv). Its failure never fails setup.
bash "$root/scripts/drivers.sh" >&2 || echo "setup: scripts/drivers.sh failed (ignored)" >&2
echo "$out"

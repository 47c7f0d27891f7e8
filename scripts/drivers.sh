#!/usr/bin/env bash
# Makes three CPU Vulkan drivers and a newer validation layer available under
# .cache/drivers, without installing anything system-wide, from Debian's registries only:
#   lavapipe-22          the system's lavapipe (mesa-vulkan-drivers, Debian 12)
#   lavapipe-25          mesa-vulkan-drivers from bookworm-backports, unpacked privately
#   swiftshader          chromium's libvk_swiftshader.so, with an absolute-path ICD json
#   validation-chromium  chromium's newer libVkLayer_khronos_validation.so, with a manifest
# Writes .cache/drivers/drivers.tsv (name status icd_json ld_library_path version note)
# and .cache/drivers/layers.tsv (name status layer_dir version note). All messages go to
# stderr; a driver that cannot be had is reported in one line and written as `missing`, and
# the script still exits 0. A rerun with everything in place uses no network.
set -euo pipefail

root=$(cd "$(dirname "$0")/.." && pwd)
out="$root/.cache/drivers"
cache="${XDG_CACHE_HOME:-$HOME/.cache}/vkengine"
debs="$cache/debs"             # downloaded .debs, kept between runs
aptdir="$cache/apt-backports"  # private apt sources and lists (bookworm-backports only)
mesa_bpo="${MESA_BPO_VERSION:-25.0.7-2~bpo12+1}"
mkdir -p "$out"

say() { echo "drivers: $*" >&2; }
drivers_tsv=()
layers_tsv=()
row() { local IFS=$'\t'; drivers_tsv+=("$*"); }
layer_row() { local IFS=$'\t'; layers_tsv+=("$*"); }
# An ICD or layer manifest copied with its library_path made absolute (and more sed edits).
manifest() { # manifest SRC DST LIBRARY [sed-expr...]
  local src=$1 dst=$2 lib=$3; shift 3
  local args=(-E -e "s#(\"library_path\"[[:space:]]*:[[:space:]]*\")[^\"]*\"#\1$lib\"#")
  for e in "$@"; do args+=(-e "$e"); done
  sed "${args[@]}" "$src" > "$dst.tmp" && mv "$dst.tmp" "$dst"
}

# --- probe: a tiny C program (no Vulkan headers needed) that reports the devices the loader
# enumerates under the current VK_DRIVER_FILES, or a layer library's own version.
probe="$out/probe/probe"
if [ ! -x "$probe" ] && command -v cc >/dev/null 2>&1; then
  mkdir -p "$out/probe"
  cat > "$out/probe/probe.c" <<'EOF'
#include <dlfcn.h>
#include <stdint.h>
#include <stdio.h>
#include <string.h>
typedef void (*fn)(void);
typedef fn (*gipa_t)(void *, const char *);
#define V(v) ((v) >> 22) & 0x7f, ((v) >> 12) & 0x3ff, (v) & 0xfff
int main(int argc, char **argv) {
  if (argc == 3 && !strcmp(argv[1], "layer")) { /* probe layer LIB: "spec\timpl" */
    void *h = dlopen(argv[2], RTLD_NOW | RTLD_LOCAL);
    if (!h) { fprintf(stderr, "%s\n", dlerror()); return 1; }
    int32_t (*en)(uint32_t *, void *) = (int32_t (*)(uint32_t *, void *))dlsym(h, "vkEnumerateInstanceLayerProperties");
    struct { char name[256]; uint32_t spec, impl; char desc[256]; } p[8];
    uint32_t n = 8;
    if (!en || en(&n, p) < 0 || n == 0) return 1;
    printf("%u.%u.%u\t%u\n", V(p[0].spec), p[0].impl);
    return 0;
  }
  /* probe devices: one line per device, "name\tdriverID\tdriverInfo\tapiVersion\tdriverVersion" */
  void *h = dlopen("libvulkan.so.1", RTLD_NOW);
  if (!h) { fprintf(stderr, "%s\n", dlerror()); return 1; }
  gipa_t gipa = (gipa_t)dlsym(h, "vkGetInstanceProcAddr");
  struct { uint32_t sType; const void *next; const char *an; uint32_t av; const char *en; uint32_t ev; uint32_t api; }
      app = {0, 0, "probe", 0, "probe", 0, (1u << 22) | (1u << 12)};
  struct { uint32_t sType; const void *next; uint32_t flags; const void *app; uint32_t nl; const char *const *l; uint32_t ne; const char *const *e; }
      ci = {1, 0, 0, &app, 0, 0, 0, 0};
  void *inst = 0, *dev[16];
  uint32_t n = 16;
  int32_t r = ((int32_t (*)(const void *, const void *, void **))gipa(0, "vkCreateInstance"))(&ci, 0, &inst);
  if (r) { fprintf(stderr, "vkCreateInstance: %d\n", r); return 1; }
  ((int32_t (*)(void *, uint32_t *, void **))gipa(inst, "vkEnumeratePhysicalDevices"))(inst, &n, dev);
  void (*props2)(void *, void *) = (void (*)(void *, void *))gipa(inst, "vkGetPhysicalDeviceProperties2");
  for (uint32_t i = 0; i < n; i++) {
    struct { uint32_t sType; void *next; uint32_t id; char name[256], info[256]; uint8_t conf[4]; } drv = {1000196000, 0, 0, "", "", {0}};
    struct { uint32_t sType; void *next; uint64_t props[1024]; } p2 = {1000059001, &drv, {0}};
    props2(dev[i], &p2);
    const uint32_t *u = (const uint32_t *)p2.props; /* apiVersion, driverVersion, vendorID, deviceID, deviceType, deviceName */
    printf("%s\t%u\t%s\t%u.%u.%u\t%u.%u.%u\n", (const char *)(u + 5), drv.id, drv.info, V(u[0]), V(u[1]));
  }
  return 0;
}
EOF
  cc -O1 -o "$out/probe/probe" "$out/probe/probe.c" -ldl || say "note: probe did not build; versions come from packages"
fi
# Devices a driver enumerates alone, cached in DIR/probe.txt until the library or json changes.
probe_driver() { # probe_driver DIR ICD LIB LD_LIBRARY_PATH
  local f="$1/probe.txt"
  if [ -x "$probe" ] && { [ ! -s "$f" ] || [ "$3" -nt "$f" ] || [ "$2" -nt "$f" ]; }; then
    env -u VK_ICD_FILENAMES -u VK_INSTANCE_LAYERS -u VK_LAYER_PATH VK_DRIVER_FILES="$2" \
      VK_LOADER_LAYERS_DISABLE='~implicit~' LD_LIBRARY_PATH="$4${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}" \
      timeout 60 "$probe" devices > "$f.tmp" 2>/dev/null || true
    mv "$f.tmp" "$f"
  fi
  [ -x "$probe" ] || return 0
  [ -s "$f" ] || return 1
}
# "Mesa 22.3.6 (LLVM 15.0.6)" -> "Mesa 22.3.6"; SwiftShader has no driverInfo: its driverVersion.
probed_version() { # probed_version DIR PREFIX-WITHOUT-DRIVERINFO
  local f="$1/probe.txt" info ver
  [ -s "$f" ] || return 1
  info=$(head -n 1 "$f" | cut -f 3); ver=$(head -n 1 "$f" | cut -f 5)
  if [ -n "$info" ]; then echo "${info% (*}"; else echo "$2 $ver"; fi
}
# stale DST SRC...: DST is missing, empty or older than one of SRC.
stale() { local d=$1 s; shift; [ -s "$d" ] || return 0; for s; do [ "$s" -nt "$d" ] && return 0; done; return 1; }
pkg_version() { dpkg-query -W -f='${Version}' "$1" 2>/dev/null; }

# --- lavapipe-22: the system's. --------------------------------------------------------
name=lavapipe-22
icd=$(find /usr/share/vulkan/icd.d -name 'lvp_icd*.json' 2>/dev/null | sort | sed -n 1p || true)
lib=$(sed -nE 's/.*"library_path"[[:space:]]*:[[:space:]]*"([^"]*)".*/\1/p' "${icd:-/dev/null}" 2>/dev/null || true)
mkdir -p "$out/$name"
if [ -z "$icd" ] || [ ! -f "$lib" ]; then
  why="no system lavapipe (install mesa-vulkan-drivers)"; say "$name unavailable: $why"; row "$name" missing "" "" "" "$why"
elif ! probe_driver "$out/$name" "$icd" "$lib" ""; then
  why="the loader enumerates no device with $icd"; say "$name unavailable: $why"; row "$name" missing "" "" "" "$why"
else
  v=$(probed_version "$out/$name" Mesa || { v=$(pkg_version mesa-vulkan-drivers); echo "Mesa ${v%%-*}"; })
  row "$name" ok "$icd" "" "$v" ""
fi

# --- lavapipe-25: mesa-vulkan-drivers from bookworm-backports, unpacked privately. ------
# Dependencies the installed system does not satisfy (libdrm2 >= 2.4.121, ...) are taken
# from backports too and unpacked into deps/, whose library folders go in LD_LIBRARY_PATH.
name=lavapipe-25
dir="$out/$name"
apt_bpo() { # apt-get/apt-cache against bookworm-backports only; /etc/apt stays untouched
  local tool=$1; shift
  local sandbox=(); [ "$(id -u)" -ne 0 ] || sandbox=(-o APT::Sandbox::User=root)
  "$tool" -o Dir::Etc::sourcelist=/dev/null -o Dir::Etc::sourceparts="$aptdir/sources" \
    -o Dir::State::Lists="$aptdir/lists" -o Dir::Cache="$aptdir/cache" "${sandbox[@]}" "$@"
}
installed_ok() { # installed_ok PKG [OP VER]: the installed version satisfies the relation
  local v; v=$(dpkg-query -W -f='${Status} ${Version}' "$1" 2>/dev/null) || return 1
  case $v in "install ok installed "*) v=${v#install ok installed } ;; *) return 1 ;; esac
  [ -z "${2:-}" ] || dpkg --compare-versions "$v" "$2" "$3"
}
fetch_lavapipe25() { # downloads (cached) and unpacks into $dir.new; echoes a reason on failure
  mkdir -p "$aptdir/sources" "$aptdir/lists/partial" "$aptdir/cache/archives/partial" "$debs"
  printf '%s\n' "Types: deb" "URIs: http://deb.debian.org/debian" "Suites: bookworm-backports" \
    "Components: main" "Signed-By: /usr/share/keyrings/debian-archive-keyring.gpg" \
    > "$aptdir/sources/backports.sources"
  # (apt-cache show exits 0 for an unknown version: look at what it prints)
  bpo_has() { apt_bpo apt-cache show --no-all-versions "$1" 2>/dev/null | grep '^Package:' >/dev/null; } # no -q: SIGPIPE + pipefail
  local try log
  for try in 1 2; do
    bpo_has "mesa-vulkan-drivers=$mesa_bpo" && break
    log=$(apt_bpo apt-get update -qq --error-on=any -o Acquire::Retries=3 2>&1) \
      || { [ "$try" -lt 2 ] || { echo "apt-get update of bookworm-backports failed: $(grep -m 1 -E '^(W|E):' <<< "$log" || tail -n 1 <<< "$log")"; return 1; }; }
  done
  bpo_has "mesa-vulkan-drivers=$mesa_bpo" \
    || { echo "mesa-vulkan-drivers $mesa_bpo is not in bookworm-backports"; return 1; }
  # Resolve: the package, then every dependency not satisfied by the installed system.
  local queue=("mesa-vulkan-drivers=$mesa_bpo") get=() item deps alt opt ok n op ver cand
  declare -A taken=()
  while [ ${#queue[@]} -gt 0 ]; do
    item=${queue[0]}; queue=("${queue[@]:1}"); get+=("$item"); taken[${item%%=*}]=${item#*=}
    deps=$(apt_bpo apt-cache show --no-all-versions "$item" | sed -nE 's/^(Pre-)?Depends: //p' | paste -sd, -)
    IFS=',' read -ra alts <<< "$deps"
    for alt in "${alts[@]}"; do
      ok=""; IFS='|' read -ra opts <<< "$alt"
      for opt in "${opts[@]}"; do
        [[ $opt =~ ^[[:space:]]*([^[:space:]:\(]+)(:[a-z0-9]+)?[[:space:]]*(\(([<>=]+)[[:space:]]*([^\)]+)\))? ]] || continue
        n=${BASH_REMATCH[1]}; op=${BASH_REMATCH[4]}; ver=${BASH_REMATCH[5]}
        if installed_ok "$n" "$op" "$ver"; then ok=1; break; fi
        if [ -n "${taken[$n]:-}" ] && { [ -z "$op" ] || dpkg --compare-versions "${taken[$n]}" "$op" "$ver"; }; then ok=1; break; fi
      done
      [ -z "$ok" ] || continue
      # Not satisfied: take the newest backports version of the first alternative that fits.
      for opt in "${opts[@]}"; do
        [[ $opt =~ ^[[:space:]]*([^[:space:]:\(]+)(:[a-z0-9]+)?[[:space:]]*(\(([<>=]+)[[:space:]]*([^\)]+)\))? ]] || continue
        n=${BASH_REMATCH[1]}; op=${BASH_REMATCH[4]}; ver=${BASH_REMATCH[5]}
        cand=$(apt_bpo apt-cache madison "$n" 2>/dev/null | awk -F'|' '/Packages/ && !n++ {gsub(/ /, "", $2); print $2}')
        if [ -n "$cand" ] && { [ -z "$op" ] || dpkg --compare-versions "$cand" "$op" "$ver"; }; then
          queue+=("$n=$cand"); taken[$n]=$cand; ok=1; break
        fi
      done
      [ -n "$ok" ] || { echo "dependency '${alt# }' is neither installed nor in bookworm-backports"; return 1; }
    done
  done
  # Download what the cache lacks (apt-get download names files NAME_VERSION_ARCH.deb, ':' as %3a).
  local want=() files=() f
  deb_of() { local v=${1#*=} f; f=$(compgen -G "$debs/${1%%=*}_${v//:/%3a}_*.deb" | sed -n 1p); [ -n "$f" ] && echo "$f"; } # NAME=VERSION -> cached file
  for item in "${get[@]}"; do
    if f=$(deb_of "$item"); then files+=("$f"); else want+=("$item"); fi
  done
  if [ ${#want[@]} -gt 0 ]; then
    say "downloading ${want[*]}"
    (cd "$debs" && apt_bpo apt-get download -qq "${want[@]}" >/dev/null 2>&1) \
      || { echo "apt-get download ${want[*]} failed"; return 1; }
    for item in "${want[@]}"; do
      f=$(deb_of "$item") || { echo "no .deb for $item after download"; return 1; }
      files+=("$f")
    done
  fi
  rm -rf "$dir.new"; mkdir -p "$dir.new/mesa" "$dir.new/deps"
  for f in "${files[@]}"; do
    case ${f##*/} in
      mesa-vulkan-drivers_*) dpkg-deb -x "$f" "$dir.new/mesa" ;;
      *) dpkg-deb -x "$f" "$dir.new/deps" ;;
    esac || { echo "dpkg-deb -x $f failed"; return 1; }
  done
  printf '%s\n' "${get[@]}" > "$dir.new/packages.txt"
}
why=""
if [ ! -f "$dir/stamp" ] || [ "$(cat "$dir/stamp")" != "$mesa_bpo" ]; then
  if why=$(fetch_lavapipe25); then
    rm -rf "$dir"; mv "$dir.new" "$dir"; echo "$mesa_bpo" > "$dir/stamp"
  else
    rm -rf "$dir.new"; why=${why:-"fetching or unpacking failed"}
  fi
fi
if [ -z "$why" ] && [ -f "$dir/stamp" ]; then
  lib=$(find "$dir/mesa" -name libvulkan_lvp.so | sed -n 1p)
  src=$(find "$dir/mesa" -name 'lvp_icd*.json' | sed -n 1p)
  ld=$(find "$dir/deps" -name '*.so*' -printf '%h\n' | sort -u | paste -sd: -)
  icd="$dir/lvp_icd.json"
  if [ -z "$lib" ] || [ -z "$src" ]; then
    why="the backports package has no lavapipe"
  else
    if stale "$icd" "$src"; then manifest "$src" "$icd" "$lib"; fi
    if probe_driver "$dir" "$icd" "$lib" "$ld"; then
      v=$(probed_version "$dir" Mesa || echo "Mesa $mesa_bpo")
      row "$name" ok "$icd" "$ld" "$v" ""; why=""
    else
      why="the loader enumerates no device with $icd"
    fi
  fi
fi
if [ -n "${why:-}" ]; then say "$name unavailable: $why"; row "$name" missing "" "" "" "$why"; fi
why=""

# --- swiftshader: chromium's. ------------------------------------------------------------
name=swiftshader
dir="$out/$name"
lib=$(dpkg -L chromium chromium-common 2>/dev/null | grep '/libvk_swiftshader\.so$' | sed -n 1p || true)
src=$(dpkg -L chromium chromium-common 2>/dev/null | grep '/vk_swiftshader_icd\.json$' | sed -n 1p || true)
mkdir -p "$dir"
if [ -z "$lib" ] || [ -z "$src" ]; then
  why="chromium (with libvk_swiftshader.so) is not installed"
else
  icd="$dir/vk_swiftshader_icd.json"
  if stale "$icd" "$src"; then manifest "$src" "$icd" "$lib"; fi
  if probe_driver "$dir" "$icd" "$lib" ""; then
    v=$(probed_version "$dir" SwiftShader || echo "SwiftShader (chromium $(pkg_version chromium))")
    row "$name" ok "$icd" "" "$v" ""
  else
    why="the loader enumerates no device with $icd"
  fi
fi
if [ -n "$why" ]; then say "$name unavailable: $why"; row "$name" missing "" "" "" "$why"; fi
why=""

# --- validation layers: the system's and chromium's (which ships no manifest). ------------
sys_dir=/usr/share/vulkan/explicit_layer.d
sys_json="$sys_dir/VkLayer_khronos_validation.json"
sys_ver=$(sed -nE 's/.*"api_version"[[:space:]]*:[[:space:]]*"([^"]*)".*/\1/p' "$sys_json" 2>/dev/null | sed -n 1p || true)
if [ -n "$sys_ver" ]; then
  layer_row validation-system ok "$sys_dir" "$sys_ver" ""
else
  why="no $sys_json (install vulkan-validationlayers)"; say "validation-system unavailable: $why"
  layer_row validation-system missing "" "" "$why"
fi
dir="$out/validation-chromium"
lib=$(dpkg -L chromium chromium-common 2>/dev/null | grep '/libVkLayer_khronos_validation\.so$' | sed -n 1p || true)
mkdir -p "$dir"
chr_ver=""; why=""
if [ -z "$lib" ]; then
  why="chromium (with libVkLayer_khronos_validation.so) is not installed"
elif [ -z "$sys_ver" ]; then
  why="no system manifest $sys_json to copy"
else
  # The version the layer reports itself (vkEnumerateInstanceLayerProperties), cached.
  if [ -x "$probe" ] && { [ ! -s "$dir/probe.txt" ] || [ "$lib" -nt "$dir/probe.txt" ]; }; then
    "$probe" layer "$lib" > "$dir/probe.txt" 2>/dev/null || : > "$dir/probe.txt"
  fi
  chr_ver=$(cut -f 1 "$dir/probe.txt" 2>/dev/null || true)
  impl=$(cut -f 2 "$dir/probe.txt" 2>/dev/null || true)
  json="$dir/VkLayer_khronos_validation.json"
  if [ -n "$chr_ver" ]; then
    if stale "$json" "$dir/probe.txt" "$sys_json"; then
      manifest "$sys_json" "$json" "$lib" \
        "s#(\"api_version\"[[:space:]]*:[[:space:]]*\")[^\"]*\"#\1$chr_ver\"#" \
        "s#(\"implementation_version\"[[:space:]]*:[[:space:]]*\")[^\"]*\"#\1$impl\"#"
    fi
  else
    if stale "$json" "$sys_json"; then manifest "$sys_json" "$json" "$lib"; fi
    chr_ver="unknown"
  fi
  layer_row validation-chromium ok "$dir" "$chr_ver" ""
fi
if [ -n "$why" ]; then
  say "validation-chromium unavailable: $why"; layer_row validation-chromium missing "" "" "$why"
fi

# --- outputs ------------------------------------------------------------------------------
printf '%s\n' "${drivers_tsv[@]}" > "$out/drivers.tsv.tmp" && mv "$out/drivers.tsv.tmp" "$out/drivers.tsv"
printf '%s\n' "${layers_tsv[@]}" > "$out/layers.tsv.tmp" && mv "$out/layers.tsv.tmp" "$out/layers.tsv"
okd=$(awk -F'\t' '$2 == "ok" {printf "%s%s", s, $1; s = ", "}' "$out/drivers.tsv")
say "$(awk -F'\t' '$2 == "ok"' "$out/drivers.tsv" | wc -l) of ${#drivers_tsv[@]} available (${okd:-none});" \
  "validation layers: system ${sys_ver:-missing}, chromium ${chr_ver:-missing}"

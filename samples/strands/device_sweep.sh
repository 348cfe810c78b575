#!/bin/bash
# The standard benchmark on a machine with a GPU that has no network and no build tools (the device
# machines this project is sometimes lent: one NVIDIA GPU, x86-64). The Release build made here
# travels with the runtime libraries it links, as Debian packages; there, only the ones that
# machine lacks are used. The binary needs glibc 2.35 or later.
#
#   here, once:  make build && samples/strands/device_sweep.sh prepare
#                (fills .gpu/: the strands binary, its SPIR-V and the .debs; .gpu/ is git-ignored)
#   there:       samples/strands/device_sweep.sh run OUT_DIR [SWEEP_OPTION ...]
#                (the options go to `strands bench --sweep`: --quick for a dry run here, say)
#                (with .gpu carried; writes sweep.json, sweep.md, sweep_simulation.png, sweep_rendering.png,
#                million.json, the two logs and machine.txt: eight files, the most the device tool brings back)
set -euo pipefail
cd "$(dirname "$0")/../.."

case "${1:-}" in
prepare)
  test -x build/samples/strands/strands || { echo "build first: make build" >&2; exit 2; }
  rm -rf .gpu && mkdir -p .gpu/debs .gpu/shaders
  cp build/samples/strands/strands .gpu/
  cp build/shaders/*.spv .gpu/shaders/
  # The shared libraries the binary needs beyond glibc, as the packages that hold them.
  (cd .gpu/debs && apt-get download libvulkan1 libglfw3 libstb0 libx11-6 libxcb1 libxau6 libxdmcp6 libbsd0 libmd0)
  du -sh .gpu
  ;;
run)
  out="${2:?usage: device_sweep.sh run OUT_DIR [SWEEP_OPTION ...]}"
  shift 2
  mkdir -p "$out"
  # Only the libraries that machine lacks, from the .debs unpacked aside (unpacking over / can
  # replace its own newer versions).
  rm -rf .gpu/root .gpu/lib && mkdir -p .gpu/root .gpu/lib
  for deb in .gpu/debs/*.deb; do dpkg -x "$deb" .gpu/root; done
  for lib in $(ldd .gpu/strands | awk '/not found/ {print $1}'); do
    cp -L .gpu/root/usr/lib/x86_64-linux-gnu/"$lib" .gpu/lib/ 2>/dev/null || echo "missing there and not packed: $lib" >&2
  done
  export LD_LIBRARY_PATH="$PWD/.gpu/lib${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}"
  icd=/usr/local/nvidia/share/vulkan/icd.d/nvidia_icd.json
  if [ -f "$icd" ]; then export VK_DRIVER_FILES="$icd"; fi
  export STRANDS_SHADER_DIR="$PWD/.gpu/shaders"
  # The GPU and its driver, and where each library the binary loads came from.
  { nvidia-smi --query-gpu=name,driver_version,memory.total --format=csv || true; echo; ldd .gpu/strands; } \
    > "$out/machine.txt" 2>&1
  # The issue's headline size as a whole frame, each pass timed (1M strands x 32 particles,
  # simulated and rendered at 1280x720 with 4x MSAA): first, as it takes seconds where the sweep
  # takes minutes, so a call cut short at its limit still has it.
  .gpu/strands bench --strands 1000000 --particles 32 --width 1280 --height 720 --msaa 4 --frames 60 \
    --json "$out/million.json" 2>&1 | tee "$out/million.log" || echo "the 1M x 32 frame failed; the sweep runs all the same" >&2
  # The CPU baseline's budget (10 s a row, --cpu-seconds) keeps the sweep's million-strand rows,
  # whose CPU frames take seconds each on one thread, within the device call's time; the sweep
  # prints each row as it ends, so sweep.log holds the rows done even if the call is cut short.
  .gpu/strands bench --sweep "$@" --json "$out/sweep.json" 2>&1 | tee "$out/sweep.log"
  ;;
*)
  echo "usage: device_sweep.sh prepare | run OUT_DIR [SWEEP_OPTION ...]" >&2
  exit 2
  ;;
esac

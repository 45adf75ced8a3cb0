#!/usr/bin/env bash
# Target libraries for the cross builds (called by scripts/setup.sh; idempotent; needs root or sudo).
#
# The cross compilers, qemu-user, qemu-system-arm and the arm-none-eabi newlib come from
# scripts/debian-packages.txt. What is left is the target side of the libraries the Linux daemon links:
# Debian multiarch (arm64 and armhf) puts libgpiod's headers, .so and .pc files under
# /usr/lib/<triplet>/, where Debian's cross g++ (sysroot /) finds them and qemu-user (-L /usr/<triplet>,
# falling back to /) loads them. See docs/toolchains.md.
#
# DRIFTWATCH_CROSS_SKIP=1 skips this step (host-only machines).
set -euo pipefail
[ "${DRIFTWATCH_CROSS_SKIP:-0}" = "1" ] && { echo "setup-cross: skipped (DRIFTWATCH_CROSS_SKIP=1)"; exit 0; }

arches=(arm64 armhf)
# -dev packages with compiled code that the project links, for each target architecture (Multi-Arch: same,
# so their versions match the amd64 ones). Header-only ones (Eigen, Catch2, CLI11, nlohmann-json) need none.
libs=(libgpiod-dev zlib1g-dev)

sudo=""
[ "$(id -u)" -eq 0 ] || sudo="sudo"

added=0
for a in "${arches[@]}"; do
  if ! dpkg --print-foreign-architectures | grep -qx "$a"; then
    echo "setup-cross: dpkg --add-architecture $a"
    $sudo dpkg --add-architecture "$a"
    added=1
  fi
done

missing=()
for a in "${arches[@]}"; do
  for p in "${libs[@]}"; do
    dpkg-query -W -f='${Status}' "$p:$a" 2>/dev/null | grep -q "install ok installed" || missing+=("$p:$a")
  done
done

if [ ${#missing[@]} -gt 0 ]; then
  if [ "$added" = 1 ] || ! apt-cache show "${missing[0]}" >/dev/null 2>&1; then
    $sudo apt-get update -qq || echo "setup-cross: apt-get update failed; trying the install with the cached lists"
  fi
  echo "setup-cross: installing ${missing[*]}"
  DEBIAN_FRONTEND=noninteractive $sudo apt-get install -y -qq --no-install-recommends "${missing[@]}"
fi
echo "setup-cross: ok (${arches[*]}: ${libs[*]})"

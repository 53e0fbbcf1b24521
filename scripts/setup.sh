# Shared by scripts/run and scripts/test (sourced): install what is missing, configure, build.
# Usage inside those scripts:  source "$(dirname "$0")/setup.sh"; crownlink_setup [extra packages...]
set -euo pipefail
CROWNLINK_ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
CROWNLINK_BUILD="${CROWNLINK_BUILD:-$CROWNLINK_ROOT/build}"

# Debian 12 packages the build needs.
CROWNLINK_PACKAGES=(build-essential cmake ninja-build pkg-config
  libopenmesh-dev libeigen3-dev libglfw3-dev libglm-dev libimgui-dev libstb-dev libnanoflann-dev
  libgtest-dev libgmock-dev libbenchmark-dev libgl-dev libgl1-mesa-dri)

crownlink_missing_packages() {
  local missing=()
  for p in "$@"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
  done
  echo "${missing[@]:-}"
}

crownlink_install() {
  local missing
  missing=$(crownlink_missing_packages "$@")
  [[ -z "$missing" ]] && return 0
  if [[ $(id -u) -eq 0 ]]; then
    echo "crownlink: installing $missing"
    export DEBIAN_FRONTEND=noninteractive
    apt-get update -qq
    # shellcheck disable=SC2086
    apt-get install -y -qq --no-install-recommends $missing
  else
    echo "crownlink: these Debian packages are missing; install them and run again:" >&2
    echo "  sudo apt-get install -y $missing" >&2
    exit 1
  fi
}

crownlink_build() {
  local jobs
  jobs=$(nproc 2>/dev/null || echo 2)
  cmake -S "$CROWNLINK_ROOT" -B "$CROWNLINK_BUILD" -G Ninja -DCMAKE_BUILD_TYPE=Release "$@"
  cmake --build "$CROWNLINK_BUILD" -j "$jobs"
}

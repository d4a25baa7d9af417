# Shared by scripts/test, scripts/demo and scripts/bench. Sourced, not run.
set -euo pipefail
STACKPICK_ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
JOBS="$(nproc 2>/dev/null || echo 2)"

# Installs the packages of scripts/deps.txt (and of any further lists named, e.g.
# scripts/deps-ci.txt) that are missing, with apt-get as root or through passwordless
# sudo; otherwise stops with the exact command to run.
stackpick_ensure_deps() {
  local missing=() pkg list
  local lists=("$STACKPICK_ROOT/scripts/deps.txt")
  for list in "$@"; do lists+=("$STACKPICK_ROOT/scripts/$list"); done
  for list in "${lists[@]}"; do
    while read -r pkg; do
      pkg="${pkg%%#*}"; pkg="${pkg//[[:space:]]/}"
      [ -z "$pkg" ] && continue
      if ! dpkg-query -W -f='${Status}' "$pkg" 2>/dev/null | grep -q "install ok installed"; then
        missing+=("$pkg")
      fi
    done < "$list"
  done
  [ ${#missing[@]} -eq 0 ] && return 0
  if ! command -v apt-get >/dev/null 2>&1; then
    echo "stackpick: missing packages (${missing[*]}) and no apt-get here; install their equivalents." >&2
    exit 1
  fi
  local sudo=""
  if [ "$(id -u)" -ne 0 ]; then
    if command -v sudo >/dev/null 2>&1 && sudo -n true 2>/dev/null; then
      sudo="sudo"
    else
      echo "stackpick: missing packages. Run:" >&2
      echo "  sudo apt-get update && sudo apt-get install -y ${missing[*]}" >&2
      exit 1
    fi
  fi
  echo "stackpick: installing ${missing[*]}"
  $sudo env DEBIAN_FRONTEND=noninteractive apt-get update -qq
  $sudo env DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${missing[@]}"
}

# Common CMake arguments: Ninja when present, ccache when present.
stackpick_cmake_args() {
  local args=()
  command -v ninja >/dev/null 2>&1 && args+=(-G Ninja)
  command -v ccache >/dev/null 2>&1 && args+=(-DCMAKE_CXX_COMPILER_LAUNCHER=ccache)
  echo "${args[@]}"
}

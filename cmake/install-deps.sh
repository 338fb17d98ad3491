#!/usr/bin/env bash
# Installs the Debian 12 packages the build and tests need. Safe to run twice: apt skips
# what is already there, and nothing is fetched when everything is installed.
set -euo pipefail
packages=(
  build-essential cmake ninja-build pkg-config
  libboost1.81-dev nlohmann-json3-dev libeigen3-dev libsqlite3-dev
  libgtest-dev libbenchmark-dev zlib1g-dev
  curl iproute2  # the README's tour queries REST with curl; its test brings up a private loopback (ip)
  libpq-dev postgresql-15  # the PostgreSQL store (libpq) and the server its tests start
  chromium nodejs
)
missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
# Debian's nodejs comes without npm (its own package); NodeSource's nodejs bundles it.
command -v npm >/dev/null 2>&1 || missing+=(npm)
if ((${#missing[@]})); then
  sudo_cmd=()
  [[ $(id -u) -eq 0 ]] || sudo_cmd=(sudo)
  echo "install-deps: installing ${missing[*]}"
  "${sudo_cmd[@]}" apt-get update -o DPkg::Lock::Timeout=600
  DEBIAN_FRONTEND=noninteractive "${sudo_cmd[@]}" apt-get install -y -o DPkg::Lock::Timeout=600 "${missing[@]}"
fi

# The browser test's npm packages (playwright-core, pinned by the committed lock file), into
# tests/browser/node_modules; again only when the lock is newer than what is installed.
browser_dir="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)/tests/browser"
if [[ -f "$browser_dir/package-lock.json" ]] &&
   { [[ ! -f "$browser_dir/node_modules/.package-lock.json" ]] ||
     [[ "$browser_dir/package-lock.json" -nt "$browser_dir/node_modules/.package-lock.json" ]]; }; then
  echo "install-deps: npm ci in tests/browser"
  npm ci --prefix "$browser_dir" --no-audit --no-fund --loglevel=error
fi

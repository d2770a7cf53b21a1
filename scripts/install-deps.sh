#!/usr/bin/env bash
# Installs kneecosim's build and run dependencies from Debian 12 packages (as root, or via sudo).
# Does nothing when everything is already installed.
set -euo pipefail
packages=(
  build-essential cmake ninja-build pkg-config git
  libfastrtps-dev libfastcdr-dev fastddsgen fastdds-tools
  libsundials-dev libeigen3-dev
  libgtest-dev libgmock-dev
  libtomlplusplus-dev libcli11-dev nlohmann-json3-dev libfmt-dev libspdlog-dev
  libssl-dev openssl
  python3 python3-matplotlib ffmpeg libplplot-dev plplot-driver-cairo
  iproute2 procps bc
  libcpp-httplib-dev chromium
)
missing=()
for package in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$package" 2>/dev/null | grep -q "install ok installed" || missing+=("$package")
done
# Node.js and npm for the dashboard's front-end packages: Debian's, unless a node with npm is
# there already (another vendor's nodejs package conflicts with Debian's npm).
if ! command -v npm >/dev/null 2>&1; then missing+=(nodejs npm); fi
if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#packages[@]} packages present"
else
  echo "install-deps: installing ${missing[*]}"
  sudo=""
  if [ "$(id -u)" -ne 0 ]; then sudo="sudo"; fi
  export DEBIAN_FRONTEND=noninteractive
  $sudo apt-get update -q
  $sudo apt-get install -y -q --no-install-recommends "${missing[@]}"
fi

# The dashboard's npm packages (web/package.json, pinned in web/package-lock.json): uPlot for the
# page, puppeteer-core for its browser test (it drives Debian's /usr/bin/chromium and downloads
# no browser). `npm ci` again only when the lock file changed.
web="$(dirname "$0")/../web"
if ! cmp -s "$web/package-lock.json" "$web/node_modules/.kneecosim-package-lock.json"; then
  echo "install-deps: npm ci in web/"
  (cd "$web" && npm ci --no-audit --no-fund --loglevel=error)
  cp "$web/package-lock.json" "$web/node_modules/.kneecosim-package-lock.json"
fi

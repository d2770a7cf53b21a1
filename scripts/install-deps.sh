#!/usr/bin/env bash
# Installs kneecosim's build and run dependencies from Debian 12 packages (as root, or via sudo).
# Does nothing when everything is already installed.
#   install-deps.sh          everything: the main job's packages and the test suite's
#   install-deps.sh --main   only what the main job (scripts/run-main.sh) needs to build and run
set -euo pipefail
main_only=false
[[ ${1:-} == --main ]] && main_only=true
# What `kneecosim run` needs to build (fastddsgen generates the IDL types at build time; the
# dashboard's web server and DDS Security are compiled into kneecosim) and to draw its plot.
packages=(
  build-essential cmake ninja-build pkg-config git
  libfastrtps-dev libfastcdr-dev fastddsgen fastdds-tools
  libsundials-dev libeigen3-dev
  libtomlplusplus-dev libcli11-dev nlohmann-json3-dev libfmt-dev
  libssl-dev openssl
  python3 libplplot-dev plplot-driver-cairo
  libcpp-httplib-dev
)
# The test suite's: GoogleTest, the plot script's matplotlib and the animations' ffmpeg, the
# shell tools of the DDS tests, the browser test's Chromium.
if ! $main_only; then
  packages+=(
    libgtest-dev libgmock-dev
    python3-matplotlib ffmpeg
    iproute2 procps bc
    chromium
  )
fi
missing=()
for package in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$package" 2>/dev/null | grep -q "install ok installed" || missing+=("$package")
done
# Node.js and npm for the dashboard's front-end packages: Debian's, unless a node with npm is
# there already (another vendor's nodejs package conflicts with Debian's npm).
if ! $main_only && ! command -v npm >/dev/null 2>&1; then missing+=(nodejs npm); fi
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
$main_only && exit 0
web="$(dirname "$0")/../web"
if ! cmp -s "$web/package-lock.json" "$web/node_modules/.kneecosim-package-lock.json"; then
  echo "install-deps: npm ci in web/"
  (cd "$web" && npm ci --no-audit --no-fund --loglevel=error)
  cp "$web/package-lock.json" "$web/node_modules/.kneecosim-package-lock.json"
fi

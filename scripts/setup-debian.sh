#!/usr/bin/env bash
# Install exactly the Debian 12 (bookworm) packages anacald needs to build, test and run.
# Non-interactive and idempotent: packages already present are left alone.
set -euo pipefail

packages=(
  # toolchain
  g++ cmake make pkg-config git
  # RPC
  protobuf-compiler protobuf-compiler-grpc libgrpc++-dev libprotobuf-dev grpc-proto
  # numerics, FITS, config, CLI, logging
  libeigen3-dev libfftw3-dev libcfitsio-dev libyaml-cpp-dev libcli11-dev nlohmann-json3-dev
  libspdlog-dev libfmt-dev
  # GZIP tiles of compressed FITS images are inflated with zlib before CFITSIO decodes them
  zlib1g-dev
  # world coordinates (core/wcs): every standard WCS form, SIP
  wcslib-dev
  # SHA-256 of inputs and outputs (core/core: OpenSSL's libcrypto, EVP interface)
  libssl-dev
  # tests and benchmarks
  libgtest-dev libgmock-dev libbenchmark-dev fitsverify
  # Python client and tests (Debian's /usr/bin/python3)
  python3 python3-numpy python3-astropy python3-grpcio python3-protobuf python3-yaml python3-matplotlib
  # the offline wheel build of the Python client
  python3-pip python3-setuptools python3-wheel
  # certificates for the TLS tests
  openssl
)

missing=()
for p in "${packages[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if ((${#missing[@]} == 0)); then
  echo "setup-debian: all ${#packages[@]} packages present"
  exit 0
fi
echo "setup-debian: installing ${missing[*]}"
SUDO=""
[[ $(id -u) -eq 0 ]] || SUDO="sudo"
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"

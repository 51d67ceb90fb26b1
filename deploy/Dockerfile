# anacald + anacal-cli on Debian 12 (bookworm), Debian packages only.
# Build:  docker build -f deploy/Dockerfile -t anacal/anacald:0.1 .      (from the repository root)
# Run:    docker run --rm -p 127.0.0.1:50051:50051 -v /data:/data:ro anacal/anacald:0.1
# The image is also the Shifter / podman-hpc image for `anacal-cli measure --local` on HPC.

# ---- build stage: the -dev packages of scripts/setup-debian.sh ------------------------------
FROM debian:bookworm AS build
RUN apt-get update && apt-get install -y --no-install-recommends \
      g++ cmake make pkg-config git \
      protobuf-compiler protobuf-compiler-grpc libgrpc++-dev libprotobuf-dev grpc-proto \
      libeigen3-dev libfftw3-dev libcfitsio-dev libyaml-cpp-dev libcli11-dev nlohmann-json3-dev \
      libspdlog-dev libfmt-dev zlib1g-dev wcslib-dev \
      libgtest-dev libgmock-dev libbenchmark-dev fitsverify \
      python3 python3-numpy python3-astropy python3-grpcio python3-protobuf \
      python3-pip python3-setuptools python3-wheel python3-yaml python3-matplotlib openssl \
 && rm -rf /var/lib/apt/lists/*
WORKDIR /src
COPY . .
# The test suites are not built here (the image ships the binaries); CI runs them on the same
# package set (scripts/setup-debian.sh).
RUN cmake -S . -B build -DCMAKE_BUILD_TYPE=Release -DCMAKE_INSTALL_PREFIX=/opt/anacal \
      -DANACAL_BUILD_TESTS=OFF -DANACAL_BUILD_BENCH=OFF \
 && cmake --build build -j"$(nproc)" \
 && cmake --install build \
 && python3 -m pip wheel --no-deps --no-build-isolation --no-index build/python -w /opt/anacal/share/python \
 && install -D -m 0644 deploy/anacald.yaml /opt/anacal/etc/anacald.yaml

# ---- runtime stage: shared libraries only (from ldd of the two binaries) -----------------------
FROM debian:bookworm-slim
RUN apt-get update && apt-get install -y --no-install-recommends \
      libgrpc++1.51 libprotobuf32 libfftw3-double3 libcfitsio10 libwcs7 libyaml-cpp0.7 libspdlog1.10 libfmt9 \
      ca-certificates \
 && rm -rf /var/lib/apt/lists/* \
 && useradd --system --uid 10001 --user-group --home-dir /var/lib/anacald --create-home anacal \
 && install -d -o anacal -g anacal /var/lib/anacald/spool /var/lib/anacald/results /run/anacald
COPY --from=build /opt/anacal /opt/anacal
COPY deploy/anacald.yaml /etc/anacal/anacald.yaml
ENV PATH=/opt/anacal/bin:$PATH
USER anacal
WORKDIR /var/lib/anacald
EXPOSE 50051
# The container is the network boundary: listen on all interfaces. Anything beyond loopback
# port-forwarding needs TLS (--tls-cert/--tls-key, see deploy/README.md).
ENTRYPOINT ["/opt/anacal/bin/anacald"]
CMD ["--config", "/etc/anacal/anacald.yaml", "--listen", "0.0.0.0:50051", "--allow-insecure-remote"]
HEALTHCHECK --interval=30s --timeout=10s --start-period=60s --retries=3 \
  CMD ["/opt/anacal/bin/anacal-cli", "--server", "127.0.0.1:50051", "health"]
# docker stop must outlast the drain: `docker stop -t 90` (or stop_grace_period in compose).
STOPSIGNAL SIGTERM

# anacald + anacal-cli on Debian 12 (bookworm), Debian packages only. Two images from one file:
#   docker build -f deploy/Dockerfile --target anacald -t anacal/anacald:0.1 .   # the daemon, slim
#   docker build -f deploy/Dockerfile -t anacal/anacal:0.1 .                     # + Debian's Python
#                                                                                 #   and anacal_client
# (from the repository root; .dockerignore keeps build trees, tests and campaign data out).
# Run:    docker run --rm -p 127.0.0.1:50051:50051 -v /data:/data:ro anacal/anacald:0.1
#         docker run --rm -v $PWD:/w anacal/anacal:0.1 anacal-cli measure --local /w/img.fits -o /w/cat.fits
#         docker run --rm anacal/anacal:0.1 python3 -c 'import anacal_client; print(anacal_client.__version__)'
# The second image is the Shifter / podman-hpc image at NERSC (deploy/slurm/measure-array.sh).

# ---- build stage: the -dev packages the binaries and the wheel need (no test or bench tools) ---
FROM debian:bookworm AS build
RUN apt-get update && apt-get install -y --no-install-recommends \
      g++ cmake make pkg-config git \
      protobuf-compiler protobuf-compiler-grpc libgrpc++-dev libprotobuf-dev grpc-proto \
      libeigen3-dev libfftw3-dev libcfitsio-dev libyaml-cpp-dev libcli11-dev nlohmann-json3-dev \
      libspdlog-dev libfmt-dev zlib1g-dev wcslib-dev \
      python3 python3-grpcio python3-protobuf python3-pip python3-setuptools python3-wheel \
 && rm -rf /var/lib/apt/lists/*
WORKDIR /src
COPY . .
# The test suites are not built here (the image ships the binaries); CI runs them on the full
# package set (scripts/setup-debian.sh).
RUN cmake -S . -B build -DCMAKE_BUILD_TYPE=Release -DCMAKE_INSTALL_PREFIX=/opt/anacal \
      -DANACAL_BUILD_TESTS=OFF -DANACAL_BUILD_BENCH=OFF \
 && cmake --build build -j"$(nproc)" \
 && cmake --install build \
 && python3 -m pip wheel --no-deps --no-build-isolation --no-index build/python -w /opt/anacal/share/python \
 && install -D -m 0644 deploy/anacald.yaml /opt/anacal/etc/anacald.yaml \
 && install -D -m 0755 deploy/entrypoint.sh /opt/anacal/bin/anacal-entrypoint

# ---- the daemon image: shared libraries only (from ldd of the two binaries) -------------------
FROM debian:bookworm-slim AS anacald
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
# No arguments: anacald on 0.0.0.0:50051 with /etc/anacal/anacald.yaml; "anacal-cli ..." or
# "anacald ..." run that program; flags ("--threads 4") go to anacald (deploy/entrypoint.sh).
ENTRYPOINT ["/opt/anacal/bin/anacal-entrypoint"]
HEALTHCHECK --interval=30s --timeout=10s --start-period=60s --retries=3 \
  CMD ["/opt/anacal/bin/anacal-cli", "--server", "127.0.0.1:50051", "health"]
# docker stop must outlast the drain: `docker stop -t 90` (or stop_grace_period in compose).
STOPSIGNAL SIGTERM

# ---- the full image (default): the daemon image + Debian's Python with anacal_client ----------
FROM anacald AS anacal
USER root
RUN apt-get update && apt-get install -y --no-install-recommends \
      python3 python3-numpy python3-astropy python3-grpcio python3-protobuf python3-matplotlib \
 && rm -rf /var/lib/apt/lists/*
# The wheel into its own directory on PYTHONPATH (Debian's Python refuses pip installs into
# /usr; nothing but our package is installed, its dependencies are the Debian packages above).
RUN python3 -c "import glob, zipfile; zipfile.ZipFile(glob.glob('/opt/anacal/share/python/anacal_client-*.whl')[0]).extractall('/opt/anacal/python')"
ENV PYTHONPATH=/opt/anacal/python
USER anacal

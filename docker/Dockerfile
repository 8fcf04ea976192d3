# NavMark's server on Debian 12: navmark-server (gRPC) and the navmark tool (migrate, ingest,
# summary). Build from the repository root:
#   docker build -f docker/Dockerfile -t navmark .
# Both talk to the PostGIS given by NAVMARK_DB (see compose.yaml).
FROM debian:12 AS build
WORKDIR /src
COPY scripts/setup.sh scripts/setup.sh
RUN scripts/setup.sh
COPY . .
RUN cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release -DNAVMARK_BUILD_TESTS=OFF \
      -DNAVMARK_BUILD_BENCHMARKS=OFF \
 && cmake --build build --parallel

FROM debian:12
# The runtime libraries, one list shared with the test that checks it against the binaries.
COPY docker/runtime-packages.txt /tmp/runtime-packages.txt
RUN apt-get update \
 && DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends \
      $(grep -v '^#' /tmp/runtime-packages.txt) \
 && rm -rf /var/lib/apt/lists/* /tmp/runtime-packages.txt
COPY --from=build /src/build/bin/navmark /src/build/bin/navmark-server /usr/local/bin/
RUN useradd --system --home /var/lib/navmark navmark
USER navmark
EXPOSE 50051
# navmark-server applies pending migrations when it starts. Mount the tokens file at
# /etc/navmark/tokens; add --tls-cert/--tls-key when the port leaves the host.
ENTRYPOINT ["/bin/sh", "-c", "exec navmark-server --db \"$NAVMARK_DB\" --tokens /etc/navmark/tokens --listen 0.0.0.0:50051 \"$@\"", "navmark-server"]

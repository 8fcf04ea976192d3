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
RUN apt-get update \
 && DEBIAN_FRONTEND=noninteractive apt-get install -y --no-install-recommends \
      libgdal32 libproj25 proj-data libopencv-core406 libopencv-features2d406 \
      libopencv-imgproc406 libopencv-flann406 libgeographiclib23 libpq5 libssl3 \
      libgrpc++1.51 libgrpc29 libprotobuf32 libc-ares2 libxxhash0 ca-certificates \
 && rm -rf /var/lib/apt/lists/*
COPY --from=build /src/build/bin/navmark /src/build/bin/navmark-server /usr/local/bin/
RUN useradd --system --home /var/lib/navmark navmark
USER navmark
EXPOSE 50051
# navmark-server applies pending migrations when it starts. Mount the tokens file at
# /etc/navmark/tokens; add --tls-cert/--tls-key when the port leaves the host.
ENTRYPOINT ["/bin/sh", "-c", "exec navmark-server --db \"$NAVMARK_DB\" --tokens /etc/navmark/tokens --listen 0.0.0.0:50051 \"$@\"", "navmark-server"]

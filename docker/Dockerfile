# NavMark server-side tools on Debian 12. Build from the repository root:
#   docker build -f docker/Dockerfile -t navmark .
# The image holds build/bin/ (today: the `navmark` tool - db migrate, ingest, summary; the
# gRPC `navmark-server` joins it when the service lands) and talks to the PostGIS given by
# NAVMARK_DB (see compose.yaml).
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
 && rm -rf /var/lib/apt/lists/*
COPY --from=build /src/build/bin/navmark /usr/local/bin/navmark
RUN useradd --system --home /var/lib/navmark navmark
USER navmark
ENTRYPOINT ["/bin/sh", "-c", "exec navmark \"$@\" --db \"$NAVMARK_DB\"", "navmark"]
CMD ["db", "migrate"]

# armplan service image: build with cargo, run on a slim image as a non-root user.
#
# No Docker engine runs on the project's machines (and no base image can be pulled), so
# CI proves this file by running its two steps exactly (scripts/test.sh):
#   build: cargo build --release --locked --bin armplan
#   run:   ARMPLAN_LISTEN=... ARMPLAN_DATA_DIR=... target/release/armplan serve
#          then waits for /healthz and runs `armplan healthcheck`, the HEALTHCHECK below.
# Keep those lines and scripts/test.sh in step.

FROM rust:1.95-slim-bookworm AS build
WORKDIR /src
COPY . .
RUN cargo build --release --locked --bin armplan

FROM debian:bookworm-slim
# A system user without a login shell owns the data directory (the volume).
RUN useradd --system --uid 10001 --user-group --home-dir /var/lib/armplan --shell /usr/sbin/nologin armplan \
    && install -d -o armplan -g armplan /var/lib/armplan /var/lib/armplan/data
COPY --from=build /src/target/release/armplan /usr/local/bin/armplan
USER 10001:10001
WORKDIR /var/lib/armplan
ENV ARMPLAN_LISTEN=0.0.0.0:8080 \
    ARMPLAN_DATA_DIR=/var/lib/armplan/data
VOLUME ["/var/lib/armplan/data"]
EXPOSE 8080
# `armplan healthcheck` GETs /healthz on ARMPLAN_LISTEN (0.0.0.0 means this host): no curl
# in the image.
HEALTHCHECK --interval=10s --timeout=5s --start-period=5s --retries=3 CMD ["armplan", "healthcheck"]
ENTRYPOINT ["armplan"]
CMD ["serve"]

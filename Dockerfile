# armplan service image: build with cargo, run on a slim image as a non-root user.
#
# No Docker engine runs on the project's machines (and no base image can be pulled), so
# CI proves this file by running its two steps exactly (scripts/test.sh):
#   build: cargo build --release --locked --bin armplan
#   run:   ARMPLAN_LISTEN=... ARMPLAN_DATA_DIR=... target/release/armplan serve
#          then waits for /healthz and runs `armplan healthcheck`, the HEALTHCHECK below.
# Keep those lines and scripts/test.sh in step.
#
# Layers: the dependencies are built from a skeleton of the workspace (every Cargo.toml,
# Cargo.lock, and a stub for every crate root), so a change to the sources alone reuses
# that layer and rebuilds only the workspace's own crates. The skeleton is derived from
# the tree, so a new workspace member needs no change here.

FROM rust:1.95-slim-bookworm AS skeleton
WORKDIR /src
COPY . .
# Manifests and lock file as they are; `fn main() { }` for binaries, tests, benches,
# examples and build scripts; an empty `lib.rs`. The result only changes when a manifest
# does or a file is added or removed under a `tests/`, `benches/` or `examples/` folder
# (stubbed whether it is a target or a module), so the layer built from it stays cached.
RUN mkdir /skeleton \
    && cp Cargo.lock /skeleton/ \
    && find . -path ./target -prune -o -name Cargo.toml -exec cp --parents {} /skeleton/ \; \
    && find . -path ./target -prune -o -type f -name '*.rs' \
        \( -path '*/src/main.rs' -o -path '*/src/bin/*' -o -path '*/benches/*' \
           -o -path '*/tests/*' -o -path '*/examples/*' -o -name build.rs \) \
        -exec sh -c 'for f in "$@"; do mkdir -p "/skeleton/${f%/*}"; echo "fn main() { }" > "/skeleton/$f"; done' sh {} + \
    && find . -path ./target -prune -o -type f -path '*/src/lib.rs' \
        -exec sh -c 'for f in "$@"; do mkdir -p "/skeleton/${f%/*}"; : > "/skeleton/$f"; done' sh {} +

FROM rust:1.95-slim-bookworm AS build
WORKDIR /src
# The dependency layer: rebuilt only when the skeleton changes.
COPY --from=skeleton /skeleton/ ./
RUN cargo build --release --locked --bin armplan
COPY . .
# The copied sources keep their modification times, which can be older than the stub
# build above: touch them so that cargo rebuilds the workspace's crates from them.
RUN find . -path ./target -prune -o -type f -name '*.rs' -exec touch {} + \
    && cargo build --release --locked --bin armplan \
    && strip target/release/armplan

FROM debian:bookworm-slim
# A system user and group `armplan`, both 10001, without a login shell, own the data
# directory (the volume).
RUN groupadd --system --gid 10001 armplan \
    && useradd --system --uid 10001 --gid 10001 --no-create-home \
        --home-dir /var/lib/armplan --shell /usr/sbin/nologin armplan \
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

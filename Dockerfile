# syntax=docker/dockerfile:1
# grasplab's service image: `docker build -t grasplab .` then
#   docker run -p 8080:8080 -v grasplab-data:/data grasplab
# The first start prints an API token on stderr (`docker logs`); see docs/operations.md, "Running in Docker".
# This file cannot be built on the development machine (no Docker engine there): keep it in step with
# docs/operations.md and with `grasplab serve --help` by hand.

# --- The dashboard's assets -------------------------------------------------------------------------
FROM node:20-bookworm-slim AS web
WORKDIR /src/web-ui
COPY web-ui/package.json web-ui/package-lock.json ./
RUN npm ci --no-audit --no-fund
COPY web-ui/ ./
# The paper's example documents, which the dashboard embeds.
COPY examples/ ../examples/
RUN npm run build

# --- Rust dependencies, cached apart from the sources (cargo-chef) ----------------------------------
FROM rust:1.95-slim-bookworm AS chef
RUN cargo install cargo-chef --locked --version ^0.1
WORKDIR /src
# build.rs must not look for npm here: the web stage builds the assets.
ENV GRASPLAB_SKIP_WEB_BUILD=1 CARGO_TERM_COLOR=never

FROM chef AS planner
COPY . .
RUN cargo chef prepare --recipe-path recipe.json

FROM chef AS builder
# Compiler flags for the dependencies and the binary alike, empty by default (an image for any x86-64).
# `--build-arg RUSTFLAGS="-C target-cpu=x86-64-v3"` builds for AVX2 processors: the same results to the
# bit, and simulations 5 % to 18 % faster (docs/benchmarks.md, "Building for the machine's instruction set").
ARG RUSTFLAGS=""
COPY --from=planner /src/recipe.json recipe.json
RUN cargo chef cook --release --locked --recipe-path recipe.json --bin grasplab
COPY . .
COPY --from=web /src/web-ui/dist web-ui/dist
RUN cargo build --release --locked --bin grasplab && strip target/release/grasplab

# --- The runtime: a slim image, a non-root user, the database on a volume ---------------------------
FROM debian:bookworm-slim AS runtime
RUN apt-get update \
    && apt-get install -y --no-install-recommends ca-certificates curl \
    && rm -rf /var/lib/apt/lists/* \
    && useradd --system --uid 10001 --user-group --home-dir /data --shell /usr/sbin/nologin grasplab \
    && mkdir -p /data && chown grasplab:grasplab /data
COPY --from=builder /src/target/release/grasplab /usr/local/bin/grasplab
USER grasplab
WORKDIR /data
VOLUME ["/data"]
ENV GRASPLAB_LISTEN=0.0.0.0:8080 \
    GRASPLAB_DATABASE_URL=sqlite:///data/grasplab.db \
    GRASPLAB_LOG_FORMAT=json \
    GRASPLAB_SHUTDOWN_GRACE_SECONDS=8
EXPOSE 8080
HEALTHCHECK --interval=30s --timeout=3s --start-period=15s --retries=3 \
    CMD curl -fsS http://127.0.0.1:8080/readyz || exit 1
# SIGTERM (docker stop) gives running jobs back to the queue and exits within the grace period: 8 s
# here, inside docker's default 10 s before SIGKILL. Unfinished trials resume at the next start.
STOPSIGNAL SIGTERM
ENTRYPOINT ["grasplab"]
CMD ["serve"]

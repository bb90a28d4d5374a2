# powderbed service image: `docker build -t powderbed .`,
# `docker run -p 8080:8080 -v powderbed-data:/data powderbed`.
# (Podman: `podman build --format docker`, or the HEALTHCHECK is dropped; docs/deploy.md.)

# --- build ---------------------------------------------------------------------------------
FROM rust:1.95-slim-trixie AS build
WORKDIR /src
# The dependencies, in a layer of their own: built against stand-in sources from the
# manifest and the lock file alone, so a change to the sources reuses this layer and
# rebuilds only the crate itself. Every target the manifest declares needs a file (the
# [[test]] `api`); the others (tests/*, examples/*) are found by directory and may be absent.
COPY Cargo.toml Cargo.lock ./
RUN mkdir -p src tests \
 && echo 'fn main() {}' > src/main.rs \
 && touch src/lib.rs tests/api.rs \
 && cargo build --release --locked --bin powderbed \
 && rm -rf src tests target/release/powderbed target/release/.fingerprint/powderbed-* \
           target/release/deps/powderbed-* target/release/deps/libpowderbed-*
# The whole package (see .dockerignore): Cargo checks every declared target at load time.
COPY . .
# The copied sources keep their own (older) times: touch them, so that Cargo rebuilds the
# crate over the stand-in rather than trust the stand-in's fingerprint.
RUN touch src/main.rs src/lib.rs \
 && cargo build --release --locked --bin powderbed \
 && strip target/release/powderbed

# --- runtime -------------------------------------------------------------------------------
FROM debian:trixie-slim
# No packages: SQLite is compiled into the binary, figures use its embedded font, and the
# HEALTHCHECK is the binary itself. The user and group ids are pinned (10001), so that a
# volume's ownership means the same in every build.
RUN groupadd --system --gid 10001 powderbed \
 && useradd --system --uid 10001 --gid 10001 --home-dir /data --no-create-home powderbed \
 && mkdir -p /data \
 && chown powderbed:powderbed /data
COPY --from=build /src/target/release/powderbed /usr/local/bin/powderbed
# Read at start-up (its default path: settings::DEFAULT_CONFIG_PATH); bind-mount a file of
# your own over it, or name another with POWDERBED_CONFIG. The variables below override it.
COPY configs/powderbed.toml /etc/powderbed/powderbed.toml
USER powderbed:powderbed
WORKDIR /data
# Listen on every interface inside the container; keep jobs and results in the volume.
ENV POWDERBED_BIND=0.0.0.0:8080 \
    POWDERBED_DATA_DIR=/data \
    POWDERBED_LOG_FORMAT=json
VOLUME ["/data"]
EXPOSE 8080
# `powderbed health` reads the same settings as `serve` (the file, then POWDERBED_BIND: a
# port set either way is the one probed; 0.0.0.0 is probed on 127.0.0.1) and GETs /health,
# which never needs a token; it gives up after 3 s.
HEALTHCHECK --interval=30s --timeout=5s --start-period=10s --retries=3 \
  CMD ["powderbed", "health"]
# SIGTERM starts the graceful shutdown (shutdown_deadline_s, default 10 s: give
# `docker stop --time` at least that).
STOPSIGNAL SIGTERM
ENTRYPOINT ["powderbed"]
CMD ["serve"]

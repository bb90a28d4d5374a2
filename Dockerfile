# powderbed service image: `docker build -t powderbed .`,
# `docker run -p 8080:8080 -v powderbed-data:/data powderbed`.

# --- build ---------------------------------------------------------------------------------
FROM rust:1.95-slim-trixie AS build
WORKDIR /src
# The whole package (see .dockerignore): Cargo checks every declared target at load time.
COPY . .
RUN cargo build --release --locked --bin powderbed \
 && strip target/release/powderbed

# --- runtime -------------------------------------------------------------------------------
FROM debian:trixie-slim
# curl runs the HEALTHCHECK; SQLite is compiled into the binary.
RUN apt-get update \
 && apt-get install -y --no-install-recommends curl \
 && rm -rf /var/lib/apt/lists/* \
 && useradd --system --uid 10001 --user-group --home-dir /data --no-create-home powderbed \
 && mkdir -p /data \
 && chown powderbed:powderbed /data
COPY --from=build /src/target/release/powderbed /usr/local/bin/powderbed
COPY configs/powderbed.toml /etc/powderbed/powderbed.toml
USER powderbed:powderbed
WORKDIR /data
# Listen on every interface inside the container; keep jobs and results in the volume.
ENV POWDERBED_BIND=0.0.0.0:8080 \
    POWDERBED_DATA_DIR=/data \
    POWDERBED_LOG_FORMAT=json
VOLUME ["/data"]
EXPOSE 8080
# /health never needs a token, so this works with auth_tokens set too.
HEALTHCHECK --interval=30s --timeout=3s --start-period=10s --retries=3 \
  CMD curl -fsS http://127.0.0.1:8080/health || exit 1
# SIGTERM starts the graceful shutdown (shutdown_deadline_s, default 10 s: give
# `docker stop --time` at least that).
STOPSIGNAL SIGTERM
ENTRYPOINT ["powderbed"]
CMD ["serve"]

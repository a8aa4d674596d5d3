# The container image of saltus for the Kubernetes Jobs (tools/cluster/k8s-batch.yaml and
# k8s-merge.yaml). From the repository root:
#
#   docker build -f tools/cluster/Dockerfile -t saltus:latest .
#
# Stage 1 builds the release binary exactly as the README's main command does (Rust 1.95, the
# locked dependencies; gcc for the C the dependencies build). Stage 2 is Debian's slim base with
# the binary on PATH (/usr/local/bin/saltus), the scenarios and shipped terrains under
# /opt/saltus (configs/, assets/, and tools/cluster/demo-missions.toml to try a batch on), a
# user of its own (uid 10001) and /data, where the Jobs mount the manifest and the results.
FROM rust:1.95-slim-bookworm AS build
WORKDIR /src
COPY . .
RUN cargo build --release --locked

FROM debian:bookworm-slim
RUN useradd --uid 10001 --user-group --no-create-home --home-dir /data saltus \
    && mkdir -p /data && chown 10001:10001 /data
COPY --from=build /src/target/release/saltus /usr/local/bin/saltus
COPY --from=build /src/configs /opt/saltus/configs
COPY --from=build /src/assets /opt/saltus/assets
COPY --from=build /src/tools/cluster/demo-missions.toml /opt/saltus/tools/cluster/demo-missions.toml
USER 10001:10001
WORKDIR /data
CMD ["saltus", "--help"]

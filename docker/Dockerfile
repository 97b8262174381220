# twinpath service image: multi-stage, dependencies cached in their own layer,
# distroless runtime as a non-root user. Build from the repository root:
#   docker build -f docker/Dockerfile -t twinpath .
FROM rust:1.95-bookworm AS build
WORKDIR /src
# Dependencies first: this layer is rebuilt only when Cargo.toml/Cargo.lock change.
# Every bench Cargo.toml names gets a stub, so a new bench needs no edit here.
COPY Cargo.toml Cargo.lock ./
COPY crates/twinpath-core/Cargo.toml crates/twinpath-core/
RUN mkdir -p src benches examples crates/twinpath-core/src \
 && echo 'fn main() {}' > src/main.rs && touch src/lib.rs crates/twinpath-core/src/lib.rs \
 && for b in $(grep -A1 '^\[\[bench\]\]' Cargo.toml | sed -n 's/^name = "\(.*\)"/\1/p'); do echo 'fn main() {}' > benches/$b.rs; done \
 && echo 'fn main() {}' > examples/calibrate.rs \
 && cargo build --release --locked \
 && rm -rf src benches examples crates/twinpath-core/src
COPY . .
# The stub build left fresh timestamps on stub sources; touch the real ones.
RUN touch src/main.rs src/lib.rs crates/twinpath-core/src/lib.rs && cargo build --release --locked --bin twinpath \
 && mkdir -p /data

FROM gcr.io/distroless/cc-debian12:nonroot
COPY --from=build /src/target/release/twinpath /usr/local/bin/twinpath
# Sessions are journaled here: mount a volume to keep them across containers.
COPY --from=build --chown=nonroot:nonroot /data /data
VOLUME /data
ENV TWINPATH_BIND=0.0.0.0:8080 \
    RUST_LOG=info \
    TWINPATH_LOG_FORMAT=json
EXPOSE 8080
USER nonroot:nonroot
HEALTHCHECK --interval=10s --timeout=3s --start-period=5s --retries=3 \
  CMD ["/usr/local/bin/twinpath", "healthcheck"]
ENTRYPOINT ["/usr/local/bin/twinpath"]
# The journal in /data by default, as a flag (not an environment default) so
# a replica can run `serve` with TWINPATH_STORE instead: the two exclude
# each other.
CMD ["serve", "--data-dir", "/data"]

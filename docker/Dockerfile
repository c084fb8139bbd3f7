# haptic-server container demo, with hapticsim for batch runs (docker/k8s/sweep-job.yaml).
# A thin shell around the same scripts the README and CI use: scripts/install-deps.sh
# installs the Debian packages, CMake builds.
#   docker compose -f docker/compose.yaml up --build     → http://127.0.0.1:8080/
# Stage 1: build on Debian 12 with the project's install script.
FROM debian:12-slim AS build
RUN apt-get update -q && apt-get install -y -q --no-install-recommends ca-certificates && rm -rf /var/lib/apt/lists/*
WORKDIR /src
# What install-deps.sh reads: itself, the npm lock for uPlot, and web/ to vendor it into.
COPY scripts/ scripts/
COPY package.json package-lock.json ./
COPY web/ web/
RUN bash scripts/install-deps.sh && rm -rf /var/lib/apt/lists/*
COPY . .
RUN cmake -S . -B build -G Ninja -DCMAKE_BUILD_TYPE=Release -DHAPTICS_BUILD_TESTS=OFF -DHAPTICS_BUILD_BENCHMARKS=OFF \
 && cmake --build build --parallel 2 --target haptic-server hapticsim

# Stage 2: runtime libraries only, non-root user.
FROM debian:12-slim
RUN apt-get update -q \
 && apt-get install -y -q --no-install-recommends libspdlog1.10 libfmt9 curl \
 && rm -rf /var/lib/apt/lists/* \
 && useradd --system --uid 10001 --home-dir /app --shell /usr/sbin/nologin haptics
WORKDIR /app
COPY --from=build /src/build/server/haptic-server /app/haptic-server
COPY --from=build /src/build/cli/hapticsim /app/hapticsim
COPY --from=build /src/config /app/config
COPY --from=build /src/web /app/web
RUN mkdir -p /app/recordings && chown haptics /app/recordings
USER haptics
EXPOSE 8080
# Inside the container bind to all interfaces; publish the port on the host's loopback (compose.yaml).
HEALTHCHECK --interval=10s --timeout=3s --start-period=5s --retries=3 \
  CMD curl -fsS http://127.0.0.1:8080/api/v1/health || exit 1
STOPSIGNAL SIGTERM
ENTRYPOINT ["/app/haptic-server", "--config", "/app/config/server.json", "--bind", "0.0.0.0", "--recording-dir", "/app/recordings"]

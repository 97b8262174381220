# twinpath beside other site services.
#
#   docker compose -f docker/compose.yaml up --build
#     twinpath on the embedded sensor, published on 127.0.0.1:8080 only.
#   docker compose -f docker/compose.yaml --profile llm up --build
#     also Ollama, an init step that pulls the model into it, and a second
#     twinpath on 127.0.0.1:8081 whose default sensor is that model; it starts
#     only once the model is there, so its first prompt is not a 502.
#   docker compose -f docker/compose.yaml --profile replicas up --build
#     also a three-node NATS JetStream cluster, two twinpath replicas on it
#     (sessions kept three times over, no disk of their own) and HAProxy in
#     front of them on 127.0.0.1:8090: either replica serves every session,
#     and either may go.
#
# Published on loopback by default: to serve other machines, set
# TWINPATH_PUBLISH=0.0.0.0 and TWINPATH_API_KEYS (comma-separated) together.
# Ollama is never published; twinpath reaches it on the compose network.

x-twinpath: &twinpath
  build:
    context: ..
    dockerfile: docker/Dockerfile
  image: twinpath:0.1.0
  healthcheck:
    test: ["CMD", "/usr/local/bin/twinpath", "healthcheck"]
    interval: 10s
    timeout: 3s
    retries: 3
  restart: unless-stopped

x-environment: &environment
  TWINPATH_BIND: 0.0.0.0:8080
  TWINPATH_API_KEYS: ${TWINPATH_API_KEYS:-}
  TWINPATH_LOG_FORMAT: json
  RUST_LOG: info
  TWINPATH_DATA_DIR: /data

services:
  twinpath:
    <<: *twinpath
    ports:
      - "${TWINPATH_PUBLISH:-127.0.0.1}:8080:8080"
    environment:
      <<: *environment
      TWINPATH_SENSOR: lexicon
    volumes:
      - twinpath-data:/data

  twinpath-llm:
    <<: *twinpath
    profiles: ["llm"]
    ports:
      - "${TWINPATH_PUBLISH:-127.0.0.1}:8081:8080"
    environment:
      <<: *environment
      TWINPATH_SENSOR: llm
      TWINPATH_LLM_BASE_URL: http://ollama:11434/v1
      TWINPATH_LLM_MODEL: ${TWINPATH_LLM_MODEL:-qwen2.5:3b}
      # A model on CPU answers in seconds, not milliseconds.
      TWINPATH_LLM_TIMEOUT_SECS: ${TWINPATH_LLM_TIMEOUT_SECS:-60}
      TWINPATH_LLM_RETRIES: ${TWINPATH_LLM_RETRIES:-2}
    volumes:
      # Its own: two servers must never share one data directory.
      - twinpath-llm-data:/data
    depends_on:
      ollama:
        condition: service_healthy
      ollama-pull:
        condition: service_completed_successfully

  ollama:
    image: ollama/ollama:0.6.2
    profiles: ["llm"]
    volumes:
      - ollama:/root/.ollama
    healthcheck:
      # The CLI asks the server beside it; it fails until the server answers.
      test: ["CMD", "ollama", "list"]
      interval: 5s
      timeout: 5s
      retries: 12
      start_period: 10s
    restart: unless-stopped

  # The init step: pulls the model once (a no-op when the volume has it) and exits.
  ollama-pull:
    image: ollama/ollama:0.6.2
    profiles: ["llm"]
    environment:
      OLLAMA_HOST: http://ollama:11434
    entrypoint: ["ollama", "pull", "${TWINPATH_LLM_MODEL:-qwen2.5:3b}"]
    depends_on:
      ollama:
        condition: service_healthy
    restart: "no"

  # The replicated store: three JetStream servers in one cluster, so a
  # stream kept three times over loses nothing to the loss of one.
  nats-1: &nats
    image: nats:2.10.24-alpine
    profiles: ["replicas"]
    command: ["--name", "nats-1", "-js", "-sd", "/data", "-m", "8222",
              "--cluster_name", "twinpath", "--cluster", "nats://0.0.0.0:6222",
              "--routes", "nats://nats-2:6222,nats://nats-3:6222"]
    volumes:
      - nats-1:/data
    restart: unless-stopped
  nats-2:
    <<: *nats
    command: ["--name", "nats-2", "-js", "-sd", "/data", "-m", "8222",
              "--cluster_name", "twinpath", "--cluster", "nats://0.0.0.0:6222",
              "--routes", "nats://nats-1:6222,nats://nats-3:6222"]
    volumes:
      - nats-2:/data
  nats-3:
    <<: *nats
    command: ["--name", "nats-3", "-js", "-sd", "/data", "-m", "8222",
              "--cluster_name", "twinpath", "--cluster", "nats://0.0.0.0:6222",
              "--routes", "nats://nats-1:6222,nats://nats-2:6222"]
    volumes:
      - nats-3:/data

  # Two replicas of the service on that store: plain `serve`, no data
  # directory (the store and a data directory refuse each other).
  replica-1: &replica
    <<: *twinpath
    profiles: ["replicas"]
    command: ["serve"]
    environment:
      TWINPATH_BIND: 0.0.0.0:8080
      TWINPATH_STORE: nats://nats-1:4222,nats://nats-2:4222,nats://nats-3:4222
      TWINPATH_NATS_REPLICAS: "3"
      TWINPATH_API_KEYS: ${TWINPATH_API_KEYS:-}
      TWINPATH_LOG_FORMAT: json
      RUST_LOG: info
    depends_on: [nats-1, nats-2, nats-3]
  replica-2:
    <<: *replica

  # The one address clients use; a replica that fails its health check is
  # taken out of the rotation.
  balancer:
    image: haproxy:3.0.5-alpine
    profiles: ["replicas"]
    volumes:
      - ./haproxy.cfg:/usr/local/etc/haproxy/haproxy.cfg:ro
    ports:
      - "${TWINPATH_PUBLISH:-127.0.0.1}:8090:8090"
    depends_on: [replica-1, replica-2]
    restart: unless-stopped

volumes:
  twinpath-data:
  twinpath-llm-data:
  ollama:
  nats-1:
  nats-2:
  nats-3:

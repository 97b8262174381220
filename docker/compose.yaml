# twinpath beside other site services. `docker compose -f docker/compose.yaml up`
# runs the service on the embedded sensor; `--profile llm up` also starts Ollama
# and points the language-model sensor at it (pull a model into it first, e.g.
# `docker compose exec ollama ollama pull qwen2.5:3b`). `--profile replicas up`
# also starts a three-node NATS JetStream cluster, two twinpath replicas on it
# (sessions kept three times over) and HAProxy in front of them on
# 127.0.0.1:8090: either replica serves every session, and either may go.
services:
  twinpath:
    build:
      context: ..
      dockerfile: docker/Dockerfile
    image: twinpath:latest
    ports:
      - "8080:8080"
    environment:
      TWINPATH_BIND: 0.0.0.0:8080
      TWINPATH_SENSOR: ${TWINPATH_SENSOR:-lexicon}
      TWINPATH_LLM_BASE_URL: http://ollama:11434/v1
      TWINPATH_LLM_MODEL: ${TWINPATH_LLM_MODEL:-qwen2.5:3b}
      # A model on CPU answers in seconds, not milliseconds.
      TWINPATH_LLM_TIMEOUT_SECS: ${TWINPATH_LLM_TIMEOUT_SECS:-60}
      TWINPATH_LLM_RETRIES: ${TWINPATH_LLM_RETRIES:-2}
      TWINPATH_API_KEYS: ${TWINPATH_API_KEYS:-}
      TWINPATH_LOG_FORMAT: json
      RUST_LOG: info
      TWINPATH_DATA_DIR: /data
    volumes:
      - twinpath-data:/data
    healthcheck:
      test: ["CMD", "/usr/local/bin/twinpath", "healthcheck"]
      interval: 10s
      timeout: 3s
      retries: 3
    restart: unless-stopped

  ollama:
    image: ollama/ollama:latest
    profiles: ["llm"]
    volumes:
      - ollama:/root/.ollama
    ports:
      - "11434:11434"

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
    ports:
      - "127.0.0.1:4222:4222"
    restart: unless-stopped
  nats-2:
    <<: *nats
    command: ["--name", "nats-2", "-js", "-sd", "/data", "-m", "8222",
              "--cluster_name", "twinpath", "--cluster", "nats://0.0.0.0:6222",
              "--routes", "nats://nats-1:6222,nats://nats-3:6222"]
    volumes:
      - nats-2:/data
    ports: []
  nats-3:
    <<: *nats
    command: ["--name", "nats-3", "-js", "-sd", "/data", "-m", "8222",
              "--cluster_name", "twinpath", "--cluster", "nats://0.0.0.0:6222",
              "--routes", "nats://nats-1:6222,nats://nats-2:6222"]
    volumes:
      - nats-3:/data
    ports: []

  # Two replicas of the service on that store: no disk of their own.
  replica-1: &replica
    build:
      context: ..
      dockerfile: docker/Dockerfile
    image: twinpath:latest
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
    healthcheck:
      test: ["CMD", "/usr/local/bin/twinpath", "healthcheck"]
      interval: 10s
      timeout: 3s
      retries: 3
    restart: unless-stopped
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
      - "127.0.0.1:8090:8090"
    depends_on: [replica-1, replica-2]
    restart: unless-stopped

volumes:
  twinpath-data:
  ollama:
  nats-1:
  nats-2:
  nats-3:

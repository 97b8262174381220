# twinpath beside other site services.
#
#   docker compose -f docker/compose.yaml up --build
#     twinpath on the embedded sensor, published on 127.0.0.1:8080 only.
#   docker compose -f docker/compose.yaml --profile llm up --build
#     also Ollama, an init step that pulls the model into it, and a second
#     twinpath on 127.0.0.1:8081 whose default sensor is that model; it starts
#     only once the model is there, so its first prompt is not a 502.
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

volumes:
  twinpath-data:
  twinpath-llm-data:
  ollama:

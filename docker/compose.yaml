# twinpath beside other site services. `docker compose -f docker/compose.yaml up`
# runs the service on the embedded sensor; `--profile llm up` also starts Ollama
# and points the language-model sensor at it (pull a model into it first, e.g.
# `docker compose exec ollama ollama pull qwen2.5:3b`).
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

volumes:
  twinpath-data:
  ollama:

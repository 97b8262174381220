# `redocly lint openapi.yaml` (.ci/run runs it with the pinned @redocly/cli):
# the recommended rules, every one an error, less those below.
extends:
  - recommended-strict
rules:
  # /, /healthz, /openapi.yaml, /docs and /metrics are open and take no input that can be wrong: no 4xx to document.
  operation-4xx-response: off

"""Schemathesis hooks for .ci/run (SCHEMATHESIS_HOOKS=.ci/schemathesis_hooks.py).

openapi.yaml types its YAML answers (`GET /openapi.yaml`,
`GET .../nav2/map.yaml`) as the text they are: `type: string`, with
`contentMediaType: application/yaml`, so that generated clients keep them
(`contentSchema` names the parsed form). Schemathesis would parse a YAML answer
and check the document against that schema. This hook makes it check the text
instead, once the text has parsed as YAML (an answer that does not parse is a
failure).
"""

import schemathesis
import yaml

# Each YAML type Schemathesis knows, so that this hook replaces its own for each.
YAML_MEDIA_TYPES = ("text/yaml", "text/x-yaml", "application/x-yaml", "text/vnd.yaml", "application/yaml")


@schemathesis.deserializer(*YAML_MEDIA_TYPES)
def yaml_as_text(_ctx, response):
    text = response.content.decode(response.encoding or "utf-8")
    yaml.safe_load(text)
    return text

# openapi-python-client reads a body by its media type alone and knows only
# JSON, text/*, multipart and application/octet-stream: these say which of
# those each of twinpath's other media types is read as (the request still
# sends, and the answer still has, its own type).
content_type_overrides:
  image/png: application/octet-stream
  image/x-portable-graymap: application/octet-stream
  model/ifc: application/octet-stream
  application/zip: application/octet-stream
  application/yaml: text/plain

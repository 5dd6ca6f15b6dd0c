"""openapi.yaml as an OpenAPI 3.1 document, and validators for its schemas.

Shared by tests/api/contract_test.py (openapi.yaml against the CLI and the C++ contract) and
tests/contract/http_contract_test.py (openapi.yaml against the running server). Needs Debian's
python3-yaml and python3-jsonschema; importing it raises ImportError without them (callers skip).

  doc = load_openapi(path)
  problems = structure_problems(doc)        # [] when the document is well formed
  v = validator(doc, "PlanRequest")         # a Draft 2020-12 validator of components.schemas.PlanRequest
  errors(v, instance)                       # [] when instance validates
"""
import json
import re

import yaml
import jsonschema
from jsonschema import Draft202012Validator

HTTP_METHODS = {"get", "put", "post", "delete", "options", "head", "patch", "trace"}
PATH_ITEM_FIELDS = {"$ref", "summary", "description", "servers", "parameters"}
COMPONENT_KINDS = {"schemas", "responses", "parameters", "examples", "requestBodies", "headers",
                   "securitySchemes", "links", "callbacks", "pathItems"}


def load_openapi(path):
    # The YAML must be plain JSON-compatible data (no YAML-only types such as dates).
    with open(path) as f:
        doc = yaml.safe_load(f)
    json.dumps(doc)
    return doc


def walk(node, path=""):
    yield path, node
    if isinstance(node, dict):
        for k, v in node.items():
            yield from walk(v, f"{path}/{k}")
    elif isinstance(node, list):
        for i, v in enumerate(node):
            yield from walk(v, f"{path}/{i}")


def resolve(doc, ref):
    """The node a local reference ("#/a/b") names; KeyError/IndexError/TypeError when it names none."""
    node = doc
    for token in ref[2:].split("/"):
        token = token.replace("~1", "/").replace("~0", "~")
        node = node[int(token)] if isinstance(node, list) else node[token]
    return node


def deref(doc, node):
    """A Reference Object's target (followed transitively), else the node itself."""
    seen = 0
    while isinstance(node, dict) and "$ref" in node and seen < 16:
        node = resolve(doc, node["$ref"])
        seen += 1
    return node


def _schema_problems(where, schema):
    try:
        Draft202012Validator.check_schema(schema)
    except jsonschema.SchemaError as e:
        return [f"{where} is a valid 2020-12 schema: {e.message}"]
    return []


def _media_problems(doc, where, content):
    out = []
    if not isinstance(content, dict) or not content:
        return [f"{where}: content is a non-empty object"]
    for media, obj in content.items():
        if not re.fullmatch(r"[\w.+-]+/[\w.+-]+(\s*;\s*[\w.+-]+=[\w.+-]+)*", media):
            out.append(f"{where}: media type {media!r}")
        if not isinstance(obj, dict) or "schema" not in obj:
            out.append(f"{where} {media}: has a schema")
        else:
            out += _schema_problems(f"{where} {media} schema", obj["schema"])
    return out


def _header_problems(doc, where, headers):
    out = []
    for name, h in (headers or {}).items():
        h = deref(doc, h)
        if not isinstance(h, dict) or ("schema" in h) == ("content" in h):
            out.append(f"{where}: header {name} has exactly one of schema and content")
        elif "schema" in h:
            out += _schema_problems(f"{where} header {name}", h["schema"])
        if isinstance(h, dict) and ("name" in h or "in" in h):
            out.append(f"{where}: header {name} must not have name or in")
    return out


def _response_problems(doc, where, resp):
    resp = deref(doc, resp)
    out = []
    if not isinstance(resp, dict) or not isinstance(resp.get("description"), str):
        return [f"{where} has a description"]
    if "content" in resp:
        out += _media_problems(doc, where, resp["content"])
    out += _header_problems(doc, where, resp.get("headers"))
    return out


def _parameter_problems(doc, where, param):
    p = deref(doc, param)
    if not isinstance(p, dict):
        return [f"{where}: parameter is an object"]
    out = []
    if not isinstance(p.get("name"), str) or p.get("in") not in {"query", "header", "path", "cookie"}:
        out.append(f"{where}: parameter has a name and in (query, header, path, cookie)")
    if p.get("in") == "path" and p.get("required") is not True:
        out.append(f"{where}: path parameter {p.get('name')} is required")
    if ("schema" in p) == ("content" in p):
        out.append(f"{where}: parameter {p.get('name')} has exactly one of schema and content")
    elif "schema" in p:
        out += _schema_problems(f"{where} parameter {p.get('name')}", p["schema"])
    return out


def structure_problems(doc):
    """What makes doc not a well-formed OpenAPI 3.1 document (the parts this project uses), as sentences."""
    out = []
    if not (isinstance(doc.get("openapi"), str) and re.fullmatch(r"3\.1\.\d+", doc["openapi"])):
        out.append("openapi is 3.1.x")
    info = doc.get("info", {})
    if not (isinstance(info.get("title"), str) and isinstance(info.get("version"), str)):
        out.append("info.title and info.version")
    for key in doc:
        if key not in {"openapi", "info", "jsonSchemaDialect", "servers", "paths", "webhooks", "components",
                       "security", "tags", "externalDocs"} and not key.startswith("x-"):
            out.append(f"top-level member {key} is an OpenAPI field")
    paths = doc.get("paths", {})
    if not (isinstance(paths, dict) and paths):
        out.append("paths is a non-empty object")
        paths = {}
    operation_ids = set()
    for p, item in paths.items():
        if not p.startswith("/"):
            out.append(f"path {p} starts with /")
        for method, op in item.items():
            if method in PATH_ITEM_FIELDS or method.startswith("x-"):
                continue
            if method not in HTTP_METHODS:
                out.append(f"{p}: {method} is an HTTP method")
                continue
            oid = op.get("operationId")
            if oid is not None:
                if oid in operation_ids:
                    out.append(f"{p} {method}: operationId {oid} is unique")
                operation_ids.add(oid)
            for i, param in enumerate(op.get("parameters", [])):
                out += _parameter_problems(doc, f"{p} {method} parameters/{i}", param)
            if "requestBody" in op:
                body = deref(doc, op["requestBody"])
                out += _media_problems(doc, f"{p} {method} requestBody", body.get("content"))
            responses = op.get("responses", {})
            if not responses:
                out.append(f"{p} {method} has responses")
            for code, resp in responses.items():
                if not re.fullmatch(r"[1-5](\d\d|XX)|default", str(code)):
                    out.append(f"{p} {method}: response key {code}")
                out += _response_problems(doc, f"{p} {method} {code}", resp)
    components = doc.get("components", {})
    for kind in components:
        if kind not in COMPONENT_KINDS and not kind.startswith("x-"):
            out.append(f"components.{kind} is a component kind")
        for name in components[kind]:
            if not re.fullmatch(r"[a-zA-Z0-9.\-_]+", name):
                out.append(f"components.{kind}.{name}: name")
    for name, resp in components.get("responses", {}).items():
        out += _response_problems(doc, f"components.responses.{name}", resp)
    for name, param in components.get("parameters", {}).items():
        out += _parameter_problems(doc, f"components.parameters.{name}", param)
    out += _header_problems(doc, "components.headers", components.get("headers"))
    for where, node in walk(doc):
        if isinstance(node, dict) and "$ref" in node and isinstance(node["$ref"], str):
            ref = node["$ref"]
            ok = ref.startswith("#/")
            if ok:
                try:
                    resolve(doc, ref)
                except (KeyError, IndexError, TypeError, ValueError):
                    ok = False
            if not ok:
                out.append(f"{where}: $ref {ref} resolves")
    for name, schema in components.get("schemas", {}).items():
        out += _schema_problems(f"components.schemas.{name}", schema)
    return out


def schema_validator(doc, schema):
    # The document is the root resource, so "#/components/..." references resolve inside it.
    resolver = jsonschema.RefResolver(base_uri="", referrer=doc)
    return Draft202012Validator(schema, resolver=resolver)


def validator(doc, name):
    return schema_validator(doc, {"$ref": f"#/components/schemas/{name}"})


def errors(v, instance):
    return [f"{'/'.join(map(str, e.absolute_path))}: {e.message}" for e in v.iter_errors(instance)]

"""The OpenAPI document as client generators need it (issue 17), the wire unchanged.

The wire names are the conventions' (docs/conventions.md): case-sensitive ``D``, ``EI``, ``mp`` and
``Mp``. Two of them trip openapi-python-client 0.29 with its default settings, and the schema, not
the client's configuration, is where they are fixed, so any user's generator run works:

* the sweep's ``param`` enum holds ``mp`` and ``Mp``, ``k`` and ``K``, which upper-case onto one
  member name: :mod:`.schemas` gives the enum ``x-enum-varnames`` (``MP``, ``MP_NONDIMENSIONAL``);
* the generated ``from_dict`` of every model reads its input into a local ``d = dict(src_dict)`` and
  then assigns each property to a local of its snake-case name, so a property ``D`` (local ``d``)
  replaces that dict, and every later ``d.pop(...)`` fails (``AttributeError: 'Unset' object has no
  attribute 'pop'``). :func:`for_generators` lists such a property last in its model: it is then
  the last one read, and the model works (the generator reads the required properties first: such a
  property must stay optional, as every field of ``RigParams`` is). Property order carries no meaning
  in JSON Schema;
* an enum written inline in an optional property (``material``: ``anyOf`` of the enum and null) is
  generated as a class named after its place (``RigParamsMaterialType0``): :func:`for_generators`
  makes it a schema of its own, named by the property's title (``Material``), so a script writes
  ``Material.COPPER``. The same values are accepted.

``tests/server/test_api_client.py`` generates the client from the running app's schema and calls every
endpoint through it, so a new field or enum that breaks generation fails the tests.
"""
from __future__ import annotations

#: the locals of openapi-python-client's generated ``from_dict`` that a property's Python name may shadow
GENERATED_LOCALS = frozenset({"d"})


def for_generators(openapi: dict) -> dict:
    """``openapi`` with the properties that would shadow :data:`GENERATED_LOCALS` listed last in each
    model, and the inline enums of optional properties as schemas of their own."""
    schemas = openapi.get("components", {}).get("schemas", {})
    for model in list(schemas.values()):
        properties = model.get("properties")
        if not properties:
            continue
        for prop in properties.values():
            _name_inline_enum(prop, schemas)
        shadowing = [name for name in properties if name.lower() in GENERATED_LOCALS]
        if shadowing:
            model["properties"] = {**{n: s for n, s in properties.items() if n not in shadowing},
                                   **{n: properties[n] for n in shadowing}}
    return openapi


def _name_inline_enum(prop: dict, schemas: dict) -> None:
    """``anyOf: [{enum}, {null}]`` -> ``anyOf: [{$ref: Title}, {null}]``, unless ``Title`` names another schema."""
    title = prop.get("title")
    for i, member in enumerate(prop.get("anyOf", [])):
        if "enum" not in member or not title:
            continue
        named = {**member, "title": title}
        if schemas.setdefault(title, named) == named:
            prop["anyOf"][i] = {"$ref": f"#/components/schemas/{title}"}

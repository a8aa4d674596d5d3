"""The Foxglove side of `saltus run`, checked with Foxglove's own Python SDK (`foxglove-sdk`,
pinned in requirements.txt):

- every message on the foxglove.* channels of recording.mcap against the SDK's definition of
  its message: the protobuf descriptors the SDK's classes are logged with (`get_schema()`)
  give every field's name and type, and the SDK's classes (`foxglove.messages`) are built from
  each message field by field, encoded and decoded back to the same message;
- the JSON Schemas the file declares for those channels against the same descriptors;
- recording.layout.json against the SDK's layout model (`foxglove.layouts`): each panel's
  config becomes the SDK's config object of its panel type, key by key, and serialises back to
  the same JSON; the whole layout becomes the SDK's `Layout`; the topics, frames and message
  fields it names are in the recording.

The SDK ships no JSON Schemas (its schemas are protobuf), and its `Layout` is a form of its own
("version"/"content", panel types such as "ThreeDee") that it passes to its embedded viewer;
the app's "Import from file..." reads the form the app exports ("configById"/"layout", panel
ids such as "3D!name"), which saltus writes. So the layout is checked panel by panel through
the SDK's config classes, with the app's panel types mapped to the SDK's.
"""

from __future__ import annotations

import base64
import copy
import dataclasses
import json
import math
import subprocess
import types
import typing
from pathlib import Path
from typing import Any

import foxglove.layouts as fl
import foxglove.messages as fm
import pytest
from google.protobuf import descriptor_pool, message_factory
from google.protobuf.descriptor import Descriptor, FieldDescriptor
from google.protobuf.descriptor_pb2 import FileDescriptorSet
from mcap.reader import make_reader

from conftest import REPO

MARS = "configs/mars.toml"
# The Foxglove channels of crates/record/src/mcap_file.rs TOPICS, each with the SDK's class.
FOXGLOVE = {"/scene": fm.SceneUpdate, "/tf": fm.FrameTransform}
# The top-level keys of a layout as the app exports and imports it.
APP_LAYOUT_KEYS = {"configById", "globalVariables", "userNodes", "playbackConfig", "layout"}
# The app's panel types (the part of a configById key before "!", as in the layouts the app
# exports and the SDK's examples ship) -> the SDK's panel classes (whose own "panelType" is
# another name: "ThreeDee" for "3D").
APP_PANELS: dict[str, type[fl.BasePanel]] = {
    "3D": fl.ThreeDeePanel,
    "Plot": fl.PlotPanel,
    "RawMessages": fl.RawMessagesPanel,
}
# The key the app keeps a panel's own title under, in every panel's config: the SDK's model
# has it as the panel's `title`, beside its config.
PANEL_TITLE = "foxglovePanelTitle"
# The 3-D panel's settings of a topic, by the topic's schema.
TOPIC_SETTINGS = {"foxglove.SceneUpdate": fl.BaseRendererSceneUpdateTopicSettings}


class Mismatch(AssertionError):
    """Where a message, a schema or a layout departs from Foxglove's definition."""


# --- The recording ------------------------------------------------------------------------


@dataclasses.dataclass
class Recording:
    layout: dict[str, Any] = dataclasses.field(repr=False)
    # topic -> (schema name, JSON Schema)
    schemas: dict[str, tuple[str, dict[str, Any]]] = dataclasses.field(repr=False)
    messages: dict[str, list[dict[str, Any]]] = dataclasses.field(repr=False)  # topic -> JSON


@pytest.fixture(scope="module")
def recording(saltus_bin: Path, tmp_path_factory: pytest.TempPathFactory) -> Recording:
    """`saltus run` on the Mars scenario (8 runs, so that the replay's messages are there)."""
    out = tmp_path_factory.mktemp("mars")
    done = subprocess.run([str(saltus_bin), "run", MARS, "--runs", "8", "--out", str(out)],
                          cwd=REPO, capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    schemas: dict[str, tuple[str, dict[str, Any]]] = {}
    messages: dict[str, list[dict[str, Any]]] = {}
    with open(out / "recording.mcap", "rb") as f:
        for schema, channel, message in make_reader(f).iter_messages():
            assert schema is not None and schema.encoding == "jsonschema"
            assert channel.message_encoding == "json"
            schemas.setdefault(channel.topic, (schema.name, json.loads(schema.data)))
            messages.setdefault(channel.topic, []).append(json.loads(message.data))
    layout = json.loads((out / "recording.layout.json").read_text())
    return Recording(layout, schemas, messages)


# --- Foxglove's message definitions, from the SDK ------------------------------------------


def official(cls: Any) -> Descriptor:
    """The descriptor of an SDK message class: the protobuf schema the SDK logs it with."""
    schema = cls.get_schema()
    assert schema.encoding == "protobuf", schema.encoding
    pool = descriptor_pool.DescriptorPool()
    for file in FileDescriptorSet.FromString(schema.data).file:
        pool.AddSerializedFile(file.SerializeToString())
    return pool.FindMessageTypeByName(schema.name)


# Foxglove's JSON encoding writes protobuf's Timestamp and Duration as {sec, nsec} (its `time`
# and `duration`): the SDK's classes of the same names, sec's range, nsec below a second.
TIMES = {
    "google.protobuf.Timestamp": ("time", fm.Timestamp, 0, 2**32 - 1),
    "google.protobuf.Duration": ("duration", fm.Duration, -(2**31), 2**31 - 1),
}
INTEGERS = {
    FieldDescriptor.TYPE_FIXED32: (0, 2**32 - 1),
    FieldDescriptor.TYPE_UINT32: (0, 2**32 - 1),
    FieldDescriptor.TYPE_INT32: (-(2**31), 2**31 - 1),
    FieldDescriptor.TYPE_SFIXED32: (-(2**31), 2**31 - 1),
    FieldDescriptor.TYPE_SINT32: (-(2**31), 2**31 - 1),
    FieldDescriptor.TYPE_FIXED64: (0, 2**64 - 1),
    FieldDescriptor.TYPE_UINT64: (0, 2**64 - 1),
    FieldDescriptor.TYPE_INT64: (-(2**63), 2**63 - 1),
}
# The SDK's enum classes, by the protobuf enum they stand for.
ENUMS = {
    "foxglove.LinePrimitive.Type": fm.LinePrimitiveLineType,
    "foxglove.SceneEntityDeletion.Type": fm.SceneEntityDeletionType,
}


def is_int(v: Any) -> bool:
    return isinstance(v, int) and not isinstance(v, bool)


def check_message(doc: Any, desc: Descriptor, at: str = "") -> None:
    """Raises Mismatch where `doc` (a JSON message) is not a `desc` message in Foxglove's JSON
    encoding: every field present and no other, each of its type."""
    if desc.full_name in TIMES:
        _, _, lo, hi = TIMES[desc.full_name]
        if not (isinstance(doc, dict) and set(doc) == {"sec", "nsec"}):
            raise Mismatch(f"{at}: {doc!r} is not a {{sec, nsec}} {desc.full_name}")
        if not (is_int(doc["sec"]) and lo <= doc["sec"] <= hi):
            raise Mismatch(f"{at}/sec: {doc['sec']!r} out of {lo}..{hi}")
        if not (is_int(doc["nsec"]) and 0 <= doc["nsec"] < 1_000_000_000):
            raise Mismatch(f"{at}/nsec: {doc['nsec']!r} out of 0..999999999")
        return
    if not isinstance(doc, dict):
        raise Mismatch(f"{at}: {type(doc).__name__}, not a {desc.full_name} object")
    fields = {f.name: f for f in desc.fields}
    if unknown := sorted(set(doc) - set(fields)):
        raise Mismatch(f"{at}: {unknown} not fields of {desc.full_name} ({sorted(fields)})")
    if missing := sorted(set(fields) - set(doc)):
        raise Mismatch(f"{at}: {desc.full_name} without {missing}")
    for name, f in fields.items():
        if f.is_repeated:
            if not isinstance(doc[name], list):
                raise Mismatch(f"{at}/{name}: {type(doc[name]).__name__}, not an array")
            for i, v in enumerate(doc[name]):
                check_value(v, f, f"{at}/{name}/{i}")
        else:
            check_value(doc[name], f, f"{at}/{name}")


def check_value(v: Any, f: FieldDescriptor, at: str) -> None:
    t = f.type
    if t == f.TYPE_MESSAGE:
        check_message(v, f.message_type, at)
    elif t == f.TYPE_ENUM:
        values = {e.number: e.name for e in f.enum_type.values}
        if not (is_int(v) and v in values):
            raise Mismatch(f"{at}: {v!r} is no {f.enum_type.full_name} ({values})")
    elif t in (f.TYPE_DOUBLE, f.TYPE_FLOAT):
        if not ((is_int(v) or isinstance(v, float)) and math.isfinite(v)):
            raise Mismatch(f"{at}: {v!r} is not a finite number")
    elif t in INTEGERS:
        lo, hi = INTEGERS[t]
        if not (is_int(v) and lo <= v <= hi):
            raise Mismatch(f"{at}: {v!r} is not an integer in {lo}..{hi}")
    elif t == f.TYPE_BOOL:
        if not isinstance(v, bool):
            raise Mismatch(f"{at}: {v!r} is not a boolean")
    elif t == f.TYPE_STRING:
        if not isinstance(v, str):
            raise Mismatch(f"{at}: {v!r} is not a string")
    elif t == f.TYPE_BYTES:
        try:
            base64.b64decode(v, validate=True)
        except (TypeError, ValueError) as e:
            raise Mismatch(f"{at}: not base64 ({e})") from None
    else:
        raise Mismatch(f"{at}: protobuf type {t} of {f.full_name} not handled here")


def sdk_message(doc: Any, desc: Descriptor) -> Any:
    """The SDK's own object for `doc`, built field by field with the SDK's constructors, which
    refuse a field they do not have and most values of a wrong type."""
    if not isinstance(doc, dict):
        return doc  # for the SDK's constructor of the message around it to refuse
    if desc.full_name in TIMES:
        return TIMES[desc.full_name][1](**doc)
    fields = {f.name: f for f in desc.fields}
    kwargs = {}
    for name, value in doc.items():
        f = fields.get(name)
        if f is None:
            kwargs[name] = value  # for the SDK's constructor to refuse
        elif f.is_repeated:
            kwargs[name] = [sdk_value(v, f) for v in value]
        else:
            kwargs[name] = sdk_value(value, f)
    return getattr(fm, desc.name)(**kwargs)


def sdk_value(v: Any, f: FieldDescriptor) -> Any:
    if f.type == f.TYPE_MESSAGE:
        return sdk_message(v, f.message_type)
    if f.type == f.TYPE_ENUM:
        enum = ENUMS[f.enum_type.full_name]
        for name in dir(enum):
            member = getattr(enum, name)
            if isinstance(member, enum) and member.value == v:
                return member
        raise Mismatch(f"{f.full_name}: {v!r} is no member of the SDK's {enum.__name__}")
    if f.type == f.TYPE_BYTES:
        return base64.b64decode(v)
    return v


def as_json(msg: Any, desc: Descriptor) -> Any:
    """A decoded protobuf message in Foxglove's JSON encoding."""
    if desc.full_name in TIMES:
        return {"sec": msg.seconds, "nsec": msg.nanos}
    out = {}
    for f in desc.fields:
        def one(x: Any, f: FieldDescriptor = f) -> Any:
            if f.type == f.TYPE_MESSAGE:
                return as_json(x, f.message_type)
            if f.type == f.TYPE_BYTES:
                return base64.b64encode(x).decode()
            return x
        value = getattr(msg, f.name)
        out[f.name] = [one(x) for x in value] if f.is_repeated else one(value)
    return out


def check_with_sdk(doc: Any, cls: Any) -> None:
    """Raises Mismatch unless the SDK's class takes `doc` field by field and its encoding
    decodes back to `doc`, value for value."""
    desc = official(cls)
    try:
        encoded = sdk_message(doc, desc).encode()
    except (TypeError, ValueError, OverflowError) as e:
        raise Mismatch(f"the SDK's {cls.__name__} refuses it: {e}") from None
    back = as_json(message_factory.GetMessageClass(desc).FromString(encoded), desc)
    if back != doc:
        raise Mismatch(f"the SDK's {cls.__name__} does not carry it unchanged")


def check_schema(schema: Any, desc: Descriptor, at: str = "#") -> None:
    """Raises Mismatch where `schema` (a JSON Schema of ours) does not describe `desc`: its
    title, every field and no other, all required, each of its JSON type."""
    if desc.full_name in TIMES:
        title, _, lo, _ = TIMES[desc.full_name]
        props = schema.get("properties", {})
        ok = (schema.get("title") == title and set(props) == {"sec", "nsec"}
              and set(schema.get("required", [])) == {"sec", "nsec"}
              and all(p.get("type") == "integer" for p in props.values())
              and props["nsec"].get("minimum") == 0
              and props["nsec"].get("maximum") == 999_999_999
              and (lo < 0 or props["sec"].get("minimum") == 0))
        if not ok:
            raise Mismatch(f"{at}: not Foxglove's {title} {{sec, nsec}}: {schema}")
        return
    if schema.get("title") != desc.full_name or schema.get("type") != "object":
        raise Mismatch(f"{at}: title {schema.get('title')!r}, type {schema.get('type')!r}; "
                       f"expected an object {desc.full_name}")
    fields = {f.name: f for f in desc.fields}
    props = schema.get("properties", {})
    if set(props) != set(fields):
        raise Mismatch(f"{at}: properties {sorted(props)}, {desc.full_name} has {sorted(fields)}")
    if set(schema.get("required", [])) != set(fields):
        raise Mismatch(f"{at}: required {schema.get('required')}, expected all of {sorted(fields)}")
    for name, f in fields.items():
        s, where = props[name], f"{at}/properties/{name}"
        if f.is_repeated:
            if s.get("type") != "array":
                raise Mismatch(f"{where}: {s.get('type')!r}, not an array")
            s, where = s.get("items", {}), where + "/items"
        check_field_schema(s, f, where)


def check_field_schema(s: Any, f: FieldDescriptor, at: str) -> None:
    t = f.type
    if t == f.TYPE_MESSAGE:
        check_schema(s, f.message_type, at)
        return
    if t == f.TYPE_ENUM:
        ours = {c.get("const"): c.get("title") for c in s.get("oneOf", [])}
        theirs = {e.number: e.name for e in f.enum_type.values}
        if ours != theirs:
            raise Mismatch(f"{at}: constants {ours}, {f.enum_type.full_name} has {theirs}")
        return
    if t in (f.TYPE_DOUBLE, f.TYPE_FLOAT):
        expected: dict[str, Any] = {"type": "number"}
    elif t in INTEGERS:
        expected = {"type": "integer", **({"minimum": 0} if INTEGERS[t][0] == 0 else {})}
    elif t == f.TYPE_BOOL:
        expected = {"type": "boolean"}
    elif t == f.TYPE_STRING:
        expected = {"type": "string"}
    elif t == f.TYPE_BYTES:
        expected = {"type": "string", "contentEncoding": "base64"}
    else:
        raise Mismatch(f"{at}: protobuf type {t} not handled here")
    got = {k: v for k, v in s.items() if k in ("type", "minimum", "contentEncoding")}
    if got != expected:
        raise Mismatch(f"{at}: {got}, expected {expected} for {f.full_name}")


# --- The messages and schemas ---------------------------------------------------------------


def test_the_foxglove_channels_carry_the_sdks_schema_names(recording):
    names = {t: name for t, (name, _) in recording.schemas.items() if name.startswith("foxglove.")}
    assert names == {topic: cls.get_schema().name for topic, cls in FOXGLOVE.items()}
    assert names == {"/scene": "foxglove.SceneUpdate", "/tf": "foxglove.FrameTransform"}


@pytest.mark.parametrize("topic", sorted(FOXGLOVE))
def test_our_json_schema_describes_the_sdks_message(recording, topic):
    check_schema(recording.schemas[topic][1], official(FOXGLOVE[topic]))


@pytest.mark.parametrize("topic", sorted(FOXGLOVE))
def test_every_message_is_the_sdks_message(recording, topic):
    cls, messages = FOXGLOVE[topic], recording.messages[topic]
    assert len(messages) > 1
    desc = official(cls)
    for i, doc in enumerate(messages):
        check_message(doc, desc, f"{topic}[{i}]")
        check_with_sdk(doc, cls)
    if topic == "/scene":
        # What saltus draws, so what was checked: lines of both types, spheres, triangles.
        entities = [e for m in messages for e in m["entities"]]
        assert {line["type"] for e in entities for line in e["lines"]} == {0, 2}
        assert any(e["spheres"] for e in entities) and any(e["triangles"] for e in entities)


def first_with(messages: list[dict[str, Any]], kind: str) -> dict[str, Any]:
    """A SceneUpdate of a copy of the first recorded entity drawing `kind`."""
    for m in messages:
        for e in m["entities"]:
            if e[kind]:
                return {**m, "entities": [copy.deepcopy(e)]}
    raise AssertionError(f"no entity with {kind}")


def rename(d: dict[str, Any], old: str, new: str) -> None:
    d[new] = d.pop(old)


# (what is done to a real message, whether the SDK's constructors refuse it too: where they
# convert it quietly, the message check alone catches it).
SCENE_CORRUPTIONS = {
    "a renamed field": (lambda e: rename(e, "frame_locked", "framelocked"), True),
    "an extra field": (lambda e: e.update(header={}), True),
    "a missing field": (lambda e: e.pop("lifetime"), True),
    "LineType 3": (lambda e: e["lines"][0].update(type=3), True),
    "a colour as a string": (lambda e: e["lines"][0].update(color="red"), True),
    "a boolean as 1": (lambda e: e.update(frame_locked=1), True),
    "a negative index": (lambda e: e["lines"][0]["indices"].append(-1), True),
    "nsec of a whole second": (lambda e: e["timestamp"].update(nsec=1_000_000_000), True),
    "a coordinate as true": (lambda e: e["lines"][0]["points"][0].update(z=True), False),
}


@pytest.mark.parametrize("corruption", sorted(SCENE_CORRUPTIONS))
def test_a_corrupted_scene_message_is_caught(recording, corruption):
    change, sdk_refuses = SCENE_CORRUPTIONS[corruption]
    doc = first_with(recording.messages["/scene"], "lines")
    desc = official(fm.SceneUpdate)
    check_message(doc, desc)
    check_with_sdk(doc, fm.SceneUpdate)
    change(doc["entities"][0])
    with pytest.raises(Mismatch):
        check_message(doc, desc)
    if sdk_refuses:
        with pytest.raises(Mismatch):
            check_with_sdk(doc, fm.SceneUpdate)
    else:
        check_with_sdk(doc, fm.SceneUpdate)


def test_a_corrupted_transform_is_caught(recording):
    doc = copy.deepcopy(recording.messages["/tf"][-1])
    check_message(doc, official(fm.FrameTransform))
    check_with_sdk(doc, fm.FrameTransform)
    rename(doc, "child_frame_id", "child_frame")
    with pytest.raises(Mismatch, match="child_frame"):
        check_message(doc, official(fm.FrameTransform))
    with pytest.raises(Mismatch, match="refuses"):
        check_with_sdk(doc, fm.FrameTransform)


SCHEMA_CORRUPTIONS = {
    "a renamed property": lambda s: rename(s["properties"], "frame_locked", "framelocked"),
    "a property of another type": lambda s: s["properties"]["frame_id"].update(type="number"),
    "an optional property": lambda s: s["required"].remove("metadata"),
    "a LineType lost": lambda s: s["properties"]["lines"]["items"]["properties"]["type"][
        "oneOf"].pop(),
    "a sphere titled otherwise": lambda s: s["properties"]["spheres"]["items"].update(
        title="foxglove.Sphere"),
}


@pytest.mark.parametrize("corruption", sorted(SCHEMA_CORRUPTIONS))
def test_a_corrupted_schema_is_caught(recording, corruption):
    schema = copy.deepcopy(recording.schemas["/scene"][1])
    check_schema(schema, official(fm.SceneUpdate))
    SCHEMA_CORRUPTIONS[corruption](schema["properties"]["entities"]["items"])
    with pytest.raises(Mismatch):
        check_schema(schema, official(fm.SceneUpdate))


# --- The layout -----------------------------------------------------------------------------


class _Field:
    def __init__(self, name: str) -> None:
        self.name = name


def json_keys(cls: type) -> dict[str, str]:
    """JSON key -> field name of an SDK layout class, as its own `_to_dict` writes them."""
    probe = object.__new__(cls)
    for f in dataclasses.fields(cls):
        setattr(probe, f.name, _Field(f.name))
    return {k: v.name for k, v in probe._to_dict().items() if isinstance(v, _Field)}


def to_sdk(value: Any, hint: Any, at: str) -> Any:
    """`value` (JSON) as the SDK's layout model types it with `hint`; raises Mismatch where it
    does not fit: a key the SDK's class has not, a value outside a Literal, a wrong type."""
    origin, args = typing.get_origin(hint), typing.get_args(hint)
    if hint is Any:
        return value
    if isinstance(hint, type) and dataclasses.is_dataclass(hint):
        return to_model(value, hint, at)
    if origin in (typing.Union, types.UnionType):
        errors = []
        for alternative in args:
            if alternative is type(None):
                continue
            try:
                return to_sdk(value, alternative, at)
            except Mismatch as e:
                errors.append(str(e))
        raise Mismatch(f"{at}: {value!r} fits none of {hint}: {errors}")
    if origin is typing.Literal:
        if any(value == a and type(value) is type(a) for a in args):
            return value
        raise Mismatch(f"{at}: {value!r} is not one of {args}")
    if origin is list:
        if not isinstance(value, list):
            raise Mismatch(f"{at}: {value!r} is not a list")
        return [to_sdk(v, args[0], f"{at}/{i}") for i, v in enumerate(value)]
    if origin is tuple:
        if not (isinstance(value, list) and len(value) == len(args)):
            raise Mismatch(f"{at}: {value!r} is not a list of {len(args)}")
        return tuple(to_sdk(v, a, f"{at}/{i}") for i, (v, a) in enumerate(zip(value, args)))
    if origin is dict:
        if not isinstance(value, dict):
            raise Mismatch(f"{at}: {value!r} is not an object")
        return {k: to_sdk(v, args[1], f"{at}/{k}") for k, v in value.items()}
    if hint is bool and isinstance(value, bool):
        return value
    if hint is float and (is_int(value) or isinstance(value, float)):
        return value
    if hint is int and is_int(value):
        return value
    if hint is str and isinstance(value, str):
        return value
    raise Mismatch(f"{at}: {value!r} is not a {hint}")


def to_model(value: Any, cls: type, at: str) -> Any:
    if not isinstance(value, dict):
        raise Mismatch(f"{at}: {value!r} is not an object ({cls.__name__})")
    keys, hints = json_keys(cls), typing.get_type_hints(cls)
    if unknown := sorted(set(value) - set(keys)):
        raise Mismatch(f"{at}: {unknown} not in the SDK's {cls.__name__} ({sorted(keys)})")
    return cls(**{keys[k]: to_sdk(v, hints[keys[k]], f"{at}/{k}") for k, v in value.items()})


def sdk_panel(panel_id: str, config: dict[str, Any], rec: Recording) -> fl.BasePanel:
    """The SDK's panel for one configById entry; raises Mismatch where it does not fit."""
    kind = panel_id.split("!", 1)[0]
    if kind not in APP_PANELS:
        raise Mismatch(f"{panel_id}: panel type {kind!r} is none of {sorted(APP_PANELS)}")
    config = dict(config)
    title = config.pop(PANEL_TITLE, None)
    panel_cls = APP_PANELS[kind]
    sdk_config = to_sdk(config, typing.get_type_hints(panel_cls)["config"], panel_id)
    if kind == "3D":
        for topic, settings in config.get("topics", {}).items():
            if topic not in rec.schemas:
                raise Mismatch(f"{panel_id}: topic {topic} is not in the recording")
            schema = rec.schemas[topic][0]
            if schema not in TOPIC_SETTINGS:
                raise Mismatch(f"{panel_id}: topic {topic} of {schema}: no 3-D settings known")
            to_model(settings, TOPIC_SETTINGS[schema], f"{panel_id}/topics/{topic}")
    # Serialised by the SDK (no NaN allowed), the config is ours again, key for key.
    again = json.loads(sdk_config.to_json())
    if again != config:
        raise Mismatch(f"{panel_id}: the SDK's {type(sdk_config).__name__} writes {again}")
    return panel_cls(config=sdk_config, title=title)


def sdk_layout(layout: dict[str, Any], rec: Recording) -> fl.Layout:
    """The SDK's Layout for our layout; raises Mismatch where it does not fit."""
    if set(layout) != APP_LAYOUT_KEYS:
        raise Mismatch(f"top-level keys {sorted(layout)}, the app's are {sorted(APP_LAYOUT_KEYS)}")
    panels = {pid: sdk_panel(pid, c, rec) for pid, c in layout["configById"].items()}
    placed: list[str] = []
    direction = typing.get_type_hints(fl.SplitContainer)["direction"]

    def content(node: Any, at: str) -> Any:
        if isinstance(node, str):
            if node not in panels:
                raise Mismatch(f"{at}: panel {node} has no config")
            placed.append(node)
            return panels[node]
        if not (isinstance(node, dict) and {"direction", "first", "second"} <= set(node)
                <= {"direction", "first", "second", "splitPercentage"}):
            raise Mismatch(f"{at}: {node!r} is not a split of the app's layout tree")
        share = to_sdk(node.get("splitPercentage", 50), float, f"{at}/splitPercentage")
        if not 0 < share < 100:
            raise Mismatch(f"{at}/splitPercentage: {share} out of 0..100")
        return fl.SplitContainer(
            direction=to_sdk(node["direction"], direction, f"{at}/direction"),
            items=[fl.SplitItem(proportion=share, content=content(node["first"], f"{at}/first")),
                   fl.SplitItem(proportion=100 - share,
                                content=content(node["second"], f"{at}/second"))])

    tree = content(layout["layout"], "layout")
    if sorted(placed) != sorted(panels):
        raise Mismatch(f"panels placed {sorted(placed)}, configured {sorted(panels)}")
    speed = layout["playbackConfig"].get("speed")
    if not (isinstance(speed, (int, float)) and speed > 0):
        raise Mismatch(f"playbackConfig: speed {speed!r}")
    hints = typing.get_type_hints(fl.Layout)
    return fl.Layout(content=tree,
                     variables=to_sdk(layout["globalVariables"], hints["variables"], "globalVariables"),
                     user_scripts=to_sdk(layout["userNodes"], hints["user_scripts"], "userNodes"))


def field_schema(schema: dict[str, Any], path: list[str]) -> dict[str, Any]:
    """The JSON Schema of the field at `path` in a message of `schema` (through nullables)."""
    for name in path:
        alternatives = schema.get("oneOf", [schema])
        objects = [s for s in alternatives if "properties" in s]
        if not objects or name not in objects[0]["properties"]:
            raise Mismatch(f"no field {name!r} in {schema.get('title', schema)}")
        schema = objects[0]["properties"][name]
    return schema


def check_names(layout: dict[str, Any], rec: Recording) -> None:
    """Raises Mismatch where the layout names a topic, frame or field the recording has not."""
    frames = {m[k] for m in rec.messages["/tf"] for k in ("parent_frame_id", "child_frame_id")}
    for pid, config in layout["configById"].items():
        kind = pid.split("!", 1)[0]
        if kind == "3D":
            if config["followTf"] not in frames:
                raise Mismatch(f"{pid}: frame {config['followTf']} not in /tf ({sorted(frames)})")
            for topic in config["topics"]:
                if topic not in rec.schemas:
                    raise Mismatch(f"{pid}: topic {topic} not in the recording")
        elif kind == "Plot":
            for series in config["paths"]:
                topic, _, rest = series["value"].partition(".")
                if topic not in rec.schemas:
                    raise Mismatch(f"{pid}: topic {topic} not in the recording")
                leaf = field_schema(rec.schemas[topic][1], rest.split("."))
                if leaf.get("type") not in ("number", "integer"):
                    raise Mismatch(f"{pid}: {series['value']} is not a number ({leaf})")
        elif kind == "RawMessages":
            if config["topicPath"] not in rec.schemas:
                raise Mismatch(f"{pid}: topic {config['topicPath']} not in the recording")


def test_the_layout_is_the_sdks_model_panel_by_panel(recording):
    layout = sdk_layout(recording.layout, recording)
    written = json.loads(layout.to_json())
    assert written["version"] == 1
    panels: list[dict[str, Any]] = []

    def walk(node: dict[str, Any]) -> None:
        if node["type"] == "panel":
            panels.append(node)
        for item in node.get("items", []):
            walk(item["content"])

    walk(written["content"])
    assert [p["panelType"] for p in panels] == ["ThreeDee", "Plot", "RawMessages"]
    ours = recording.layout["configById"]
    plot = ours["Plot!landing-errors"]
    assert panels[1]["title"] == plot[PANEL_TITLE] == "open-loop landing error per hop, m"
    assert panels[1]["config"] == {k: v for k, v in plot.items() if k != PANEL_TITLE}
    assert panels[0]["config"] == ours["3D!mission"]
    assert panels[2]["config"] == ours["RawMessages!hops"]
    # The 3-D panel on the left (62 %), the plot above the hops on the right.
    assert written["content"]["direction"] == "row"
    assert [i["proportion"] for i in written["content"]["items"]] == [62, 38]


def test_the_layout_names_what_the_recording_has(recording):
    check_names(recording.layout, recording)


def panel(layout: dict[str, Any], kind: str) -> dict[str, Any]:
    return next(c for pid, c in layout["configById"].items() if pid.startswith(kind + "!"))


LAYOUT_CORRUPTIONS = {
    # The Plot panel's own title key of old (the app moved every panel's title to
    # foxglovePanelTitle): the SDK's PlotConfig has no such key.
    "a legacy Plot title": lambda l: panel(l, "Plot").update(title="errors"),
    "an unknown follow mode": lambda l: panel(l, "3D").update(followMode="follow-all"),
    "a distance as a string": lambda l: panel(l, "3D")["cameraState"].update(distance="far"),
    "a 2-D camera target": lambda l: panel(l, "3D")["cameraState"].update(target=[0.0, 0.0]),
    "a renamed Raw Messages key": lambda l: rename(panel(l, "RawMessages"), "topicPath",
                                                   "topic"),
    "an unknown series key": lambda l: panel(l, "Plot")["paths"][0].update(colour="red"),
    "a panel type the SDK has not": lambda l: rename(l["configById"], "RawMessages!hops",
                                                     "RawMessage!hops"),
    "a 3-D topic of another schema": lambda l: panel(l, "3D")["topics"].update(
        {"/saltus/hop": {"visible": True}}),
    "an unplaced panel": lambda l: l["configById"].update({"Plot!spare": {}}),
    "the SDK's top-level form": lambda l: l.update(version=1),
}


def assert_caught(recording, check, corrupt):
    """`check` passes the recording's layout and fails a copy that `corrupt` changed."""
    layout = copy.deepcopy(recording.layout)
    check(layout, recording)
    corrupt(layout)
    with pytest.raises(Mismatch):
        check(layout, recording)


@pytest.mark.parametrize("corruption", sorted(LAYOUT_CORRUPTIONS))
def test_a_corrupted_layout_is_caught(recording, corruption):
    assert_caught(recording, sdk_layout, LAYOUT_CORRUPTIONS[corruption])


NAME_CORRUPTIONS = {
    "a plotted topic not recorded": lambda l: panel(l, "Plot")["paths"][0].update(
        value="/saltus/montecarlo/hops.error_m.min"),
    "a plotted field not in the schema": lambda l: panel(l, "Plot")["paths"][0].update(
        value="/saltus/montecarlo/hop.error_m.p90"),
    "a plotted field that is no number": lambda l: panel(l, "Plot")["paths"][0].update(
        value="/saltus/montecarlo/hop.planned_m"),
    "a frame not in /tf": lambda l: panel(l, "3D").update(followTf="base_link"),
    "a 3-D topic not recorded": lambda l: rename(panel(l, "3D")["topics"], "/scene", "/scenes"),
    "a raw topic not recorded": lambda l: panel(l, "RawMessages").update(topicPath="/hops"),
}


@pytest.mark.parametrize("corruption", sorted(NAME_CORRUPTIONS))
def test_a_layout_naming_what_is_not_recorded_is_caught(recording, corruption):
    assert_caught(recording, check_names, NAME_CORRUPTIONS[corruption])

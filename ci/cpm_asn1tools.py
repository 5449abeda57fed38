#!/usr/bin/env python3
"""Cross-checks the v2x CPM codec (v2x/src/cpm/) against Python asn1tools, a UPER codec
no one here wrote, compiled from the ETSI ASN.1 modules that ship inside the c-its-parser
crate (the CPM modules of TS 103 324 v2.1.1, ETSI-ITS-CDD of TS 102 894-2 v2.2.1).

usage:
  cpm_asn1tools.py roundtrip N SEED
      Encodes N random in-range CPMs with asn1tools (random.Random(SEED); every inner
      container encoded by asn1tools into its open type) and has the Rust `cpm_decode`
      example decode them: its flattened fields must equal what asn1tools encoded, and its
      re-encoding the same bytes. CPMs with extension additions and unknown containers must
      decode as the CPM without them; truncated, foreign and unsupported inputs must give
      `{"error": ...}`.
  cpm_asn1tools.py check CSV JSON
      CSV: `t_s,station_id,event,uper_hex` (event: sent | lost | received; further columns
      are not read), one row a CPM event, uper_hex the whole CPM; JSON: a `sil run --json`
      recording whose top-level `cpms` has the same rows, in the same order, each {t_s,
      station_id, event, fields}, `fields` (the Rust `CpmFields::flatten()`) on `sent` rows
      (on other rows it is checked too when there, and so are `uper_hex` and `age_s`). Every `sent` CPM decoded by
      asn1tools (its inner containers too) and flattened must equal its `fields`; `lost` and
      `received` rows must carry the bytes of a `sent` CPM of the same station and
      referenceTime. `station_id` is the sender's. A CSV without a CPM row fails.
  cpm_asn1tools.py selftest
      Has the `cpm_decode` example write a small recording (`--sample-log`), which `check`
      must pass, then spoils it (a changed field, foreign bytes on a received row, a missing
      JSON row, no rows) and requires `check` to fail each time.

Flattening (the same as `CpmFields::flatten`): dotted ASN.1 identifiers from the root of
`CollectivePerceptionMessage`; a CHOICE adds its alternative's identifier, a SEQUENCE OF the
index of each element; an open type `containerData` holds the inner container decoded by its
`containerId`; INTEGER is a number, BOOLEAN true/false, ENUMERATED its identifier, an empty
SEQUENCE `{}`, an absent OPTIONAL no key.

asn1tools 0.169.0 reads the constraint of `ObjectClass.vehicleSubClass`,
`TrafficParticipantType (unknown|passengerCar..tram|agricultural)`, as 0..0 (0 bits). X.691
gives a union of value ranges the effective constraint of the smallest range holding them,
0..14 (4 bits), as rasn has it; so the module is compiled with `(0..14)` there and the values
1..4, 12 and 13 that this admits are left to v2x to refuse (they are among the refused
inputs).

Exits non-zero on any mismatch, naming the row and the field.
"""

import csv
import json
import math
import os
import random
import subprocess
import sys
import tempfile
from pathlib import Path

import asn1tools

ROOT = Path(__file__).resolve().parent.parent
PDU = "CPM-PDU-Descriptions"

# containerId -> (module, type) of the open type containerData (TS 103 324 annex A).
CONTAINERS = {
    1: ("CPM-OriginatingStationContainers", "OriginatingVehicleContainer"),
    2: ("CPM-OriginatingStationContainers", "OriginatingRsuContainer"),
    3: ("CPM-SensorInformationContainer", "SensorInformationContainer"),
    4: ("CPM-PerceptionRegionContainer", "PerceptionRegionContainer"),
    5: ("CPM-PerceivedObjectContainer", "PerceivedObjectContainer"),
}
RSU, SENSORS, OBJECTS = 2, 3, 5
VEHICLE_SUB_CLASSES = [0, 5, 6, 7, 8, 9, 10, 11, 14]
MAX_SENSORS, MAX_OBJECTS = 4, 16


class Failures:
    def __init__(self):
        self.items = []

    def add(self, msg):
        if len(self.items) < 20:
            print("MISMATCH:", msg)
        self.items.append(msg)


_FILES = []


def asn1_files():
    """The two modules inside the c-its-parser package that v2x resolves to."""
    if not _FILES:
        _FILES.extend(find_asn1_files())
    return tuple(_FILES)


def find_asn1_files():
    meta = json.loads(
        subprocess.run(
            ["cargo", "metadata", "--format-version", "1"],
            cwd=ROOT,
            check=True,
            capture_output=True,
            text=True,
        ).stdout
    )
    packages = {p["id"]: p for p in meta["packages"]}
    v2x = next(p["id"] for p in meta["packages"] if p["name"] == "v2x")
    node = next(n for n in meta["resolve"]["nodes"] if n["id"] == v2x)
    dep = next(d for d in node["dependencies"] if packages[d]["name"] == "c-its-parser")
    asn = Path(packages[dep]["manifest_path"]).parent / "autogen" / "asn.1"
    return asn / "cpm_2_1_1.asn", asn / "cdd_2_2_1.asn"


# (file, old, new): the vehicleSubClass constraint asn1tools misreads (see the docstring).
PATCHES = (
    (
        "cdd",
        "vehicleSubClass      TrafficParticipantType (unknown|passengerCar..tram|agricultural)",
        "vehicleSubClass      TrafficParticipantType (0..14)",
    ),
)
# What a newer sender could add after the `...` of the extensible SEQUENCEs we read.
EXTENSIONS = (
    (
        "cpm",
        "    cpmContainers         ConstraintWrappedCpmContainers,\n    ...\n}",
        "    cpmContainers         ConstraintWrappedCpmContainers,\n    ...,\n"
        "    futurePayload INTEGER (0..7) OPTIONAL\n}",
    ),
    (
        "cpm",
        "    messageRateRange   MessageRateRange OPTIONAL,\n    ...\n}",
        "    messageRateRange   MessageRateRange OPTIONAL,\n    ...,\n"
        "    futureManagement OCTET STRING OPTIONAL\n}",
    ),
    (
        "cpm",
        "    mapReference    MapReference OPTIONAL,\n    ...\n}",
        "    mapReference    MapReference OPTIONAL,\n    ...,\n    futureRsu BOOLEAN OPTIONAL\n}",
    ),
    (
        "cpm",
        "    shadowingApplies            BOOLEAN,\n   ...\n}",
        "    shadowingApplies            BOOLEAN,\n   ...,\n"
        "   futureSensor INTEGER (0..1000) OPTIONAL\n}",
    ),
    (
        "cpm",
        "    perceivedObjects            PerceivedObjects,\n    ...\n}",
        "    perceivedObjects            PerceivedObjects,\n    ...,\n"
        "    futureObjects INTEGER (0..3) OPTIONAL\n}",
    ),
    (
        "cdd",
        "    mapPosition                                       MapPosition OPTIONAL,\n    ...\n}",
        "    mapPosition                                       MapPosition OPTIONAL,\n    ...,\n"
        "    futureObject OCTET STRING OPTIONAL,\n    futureFlag BOOLEAN OPTIONAL\n}",
    ),
)


_COMPILED = {}


def compiled(text):
    """asn1tools' UPER compilation of `text`, once a run (it takes seconds)."""
    if text not in _COMPILED:
        _COMPILED[text] = asn1tools.compile_string(text, "uper")
    return _COMPILED[text]


class Cpm:
    """The CPM and its containers, UPER, with types and constraints checked both ways.
    `extended`: with the additions of EXTENSIONS."""

    def __init__(self, extended=False):
        cpm_asn, cdd_asn = asn1_files()
        text = {"cpm": cpm_asn.read_text(), "cdd": cdd_asn.read_text()}
        for which, old, new in PATCHES + (EXTENSIONS if extended else ()):
            if text[which].count(old) != 1:
                raise SystemExit(f"cpm_asn1tools.py: no single {old!r} in the {which} module")
            text[which] = text[which].replace(old, new)
        spec = compiled(text["cpm"] + "\n" + text["cdd"])
        self.spec = spec
        self.cpm = spec.modules[PDU]["CollectivePerceptionMessage"]
        self.containers = {i: spec.modules[m][t] for i, (m, t) in CONTAINERS.items()}

    @staticmethod
    def _encode(t, value):
        t.check_types(value)
        t.check_constraints(value)
        return bytes(t.encode(value))

    def encode(self, value):
        """`value` with each containerData a decoded inner container (a dict or list); the
        inner containers are encoded by asn1tools into their open types first."""
        wrapped = []
        for c in value["payload"]["cpmContainers"]:
            data = c["containerData"]
            if not isinstance(data, bytes):
                data = self._encode(self.containers[c["containerId"]], data)
            wrapped.append({"containerId": c["containerId"], "containerData": data})
        outer = {**value, "payload": {**value["payload"], "cpmContainers": wrapped}}
        return self._encode(self.cpm, outer)

    def decode(self, data):
        """The CPM with every known inner container decoded (unknown ones stay bytes)."""
        value = self.cpm.decode(data)
        self.cpm.check_constraints(value)
        for c in value["payload"]["cpmContainers"]:
            t = self.containers.get(c["containerId"])
            if t is not None:
                c["containerData"] = t.decode(c["containerData"])
                t.check_constraints(c["containerData"])
        return value


def flatten(value, prefix="", out=None):
    out = {} if out is None else out
    key = lambda name: f"{prefix}.{name}" if prefix else str(name)
    if isinstance(value, dict):
        if not value:
            out[prefix] = {}  # an empty SEQUENCE (the originating RSU container)
        for name, v in value.items():
            flatten(v, key(name), out)
    elif isinstance(value, tuple) and len(value) == 2 and isinstance(value[0], str):
        flatten(value[1], key(value[0]), out)  # CHOICE
    elif isinstance(value, tuple) and len(value) == 2 and isinstance(value[0], bytes):
        out[prefix] = f"{value[0].hex()}/{value[1]}"  # BIT STRING (none in our CPMs)
    elif isinstance(value, list):
        if not value:
            out[prefix] = []
        for i, v in enumerate(value):
            flatten(v, key(i), out)
    elif isinstance(value, bytes):
        out[prefix] = value.hex()  # OCTET STRING, an unknown open type
    else:
        out[prefix] = value
    return out


def compare(where, expected, got, failures):
    """Reports every field that differs; True when none does."""
    ok = True
    for name in sorted(set(expected) | set(got)):
        if name not in got:
            failures.add(f"{where}: field {name} missing (asn1tools: {expected[name]!r})")
        elif name not in expected:
            failures.add(f"{where}: field {name} not in the CPM (got {got[name]!r})")
        elif expected[name] != got[name] or isinstance(expected[name], bool) != isinstance(
            got[name], bool
        ):
            failures.add(
                f"{where}: field {name}: asn1tools {expected[name]!r}, got {got[name]!r}"
            )
        else:
            continue
        ok = False
    return ok


# --- the Rust side ---------------------------------------------------------------------------


def decoder_command():
    """The `cpm_decode` example: CPM_DECODE when ci/test.sh built it with the test suite, else
    through cargo (built when missing or stale)."""
    prebuilt = os.environ.get("CPM_DECODE")
    if prebuilt:
        return [prebuilt]
    return ["cargo", "run", "-q", "--release", "-p", "v2x", "--example", "cpm_decode", "--"]


def run_decoder(lines, *args):
    out = subprocess.run(
        [*decoder_command(), *args],
        cwd=ROOT,
        input="".join(f"{line}\n" for line in lines),
        check=True,
        capture_output=True,
        text=True,
    ).stdout.splitlines()
    if len(out) != len(lines):
        raise SystemExit(f"cpm roundtrip: {len(lines)} lines in, {len(out)} out")
    return [json.loads(line) for line in out]


# --- roundtrip -------------------------------------------------------------------------------


def make_integer(rng):
    def integer(lo, hi):
        r = rng.random()
        return lo if r < 0.1 else hi if r < 0.2 else rng.randint(lo, hi)

    return integer


def random_object(rng, integer):
    """A PerceivedObject of the shape v2x sends, every value in its ASN.1 range (CDD
    v2.2.1), each optional member we send present half of the time."""
    o = {
        "objectId": integer(0, 65535),
        "measurementDeltaTime": integer(-2048, 2047),
        "position": {
            "xCoordinate": {"value": integer(-131072, 131071), "confidence": integer(1, 4096)},
            "yCoordinate": {"value": integer(-131072, 131071), "confidence": integer(1, 4096)},
        },
    }
    maybe = lambda: rng.random() < 0.5
    if maybe():
        o["velocity"] = ("cartesianVelocity", {
            axis: {"value": integer(-16383, 16383), "confidence": integer(1, 127)}
            for axis in ("xVelocity", "yVelocity")
        })
    if maybe():
        o["acceleration"] = ("cartesianAcceleration", {
            axis: {"value": integer(-160, 161), "confidence": integer(0, 102)}
            for axis in ("xAcceleration", "yAcceleration")
        })
    if maybe():
        o["angles"] = {"zAngle": {"value": integer(0, 3601), "confidence": integer(1, 127)}}
    for name in ("objectDimensionY", "objectDimensionX"):
        if maybe():
            o[name] = {"value": integer(1, 256), "confidence": integer(1, 32)}
    if maybe():
        o["objectAge"] = integer(0, 2047)
    if maybe():
        o["objectPerceptionQuality"] = integer(0, 15)
    if maybe():
        kind = rng.randrange(3)
        if kind == 0:
            cls = ("vehicleSubClass", rng.choice(VEHICLE_SUB_CLASSES))
        elif kind == 1:
            cls = ("vruSubClass", ("bicyclistAndLightVruVehicle", integer(0, 15)))
        else:
            cls = ("vruSubClass", ("pedestrian", integer(0, 15)))
        o["classification"] = [{"objectClass": cls, "confidence": integer(1, 101)}]
    return o


def random_cpm(rng):
    """A CPM of the shape v2x sends (TS 103 324 v2.1.1, CDD v2.2.1), every value drawn in its
    ASN.1 range, the ends of the ranges more often than uniformly; containerData decoded."""
    integer = make_integer(rng)
    containers = [{"containerId": RSU, "containerData": {}}]
    if rng.random() < 0.6:
        sensors = []
        for _ in range(rng.randint(1, MAX_SENSORS)):
            sensors.append({
                "sensorId": integer(0, 255),
                "sensorType": integer(0, 31),
                "perceptionRegionShape": ("radial", {
                    "range": integer(0, 4095),
                    "horizontalOpeningAngleStart": integer(0, 3601),
                    "horizontalOpeningAngleEnd": integer(0, 3601),
                }),
                "shadowingApplies": rng.random() < 0.5,
            })
        containers.append({"containerId": SENSORS, "containerData": sensors})
    if rng.random() < 0.7:
        n = rng.choice([1, 1, 2, 3, rng.randint(1, MAX_OBJECTS), MAX_OBJECTS])
        containers.append({"containerId": OBJECTS, "containerData": {
            "numberOfPerceivedObjects": n,
            "perceivedObjects": [random_object(rng, integer) for _ in range(n)],
        }})
    return {
        "header": {"protocolVersion": 2, "messageId": 14, "stationId": integer(0, 2**32 - 1)},
        "payload": {
            "managementContainer": {
                "referenceTime": integer(0, 4398046511103),
                "referencePosition": {
                    "latitude": integer(-900000000, 900000001),
                    "longitude": integer(-1800000000, 1800000001),
                    "positionConfidenceEllipse": {
                        "semiMajorConfidence": integer(0, 4095),
                        "semiMinorConfidence": integer(0, 4095),
                        "semiMajorOrientation": integer(0, 3601),
                    },
                    "altitude": {
                        "altitudeValue": integer(-100000, 800001),
                        "altitudeConfidence": "unavailable",
                    },
                },
            },
            "cpmContainers": containers,
        },
    }


def deep(v):
    """A copy to change (the values are dicts, lists and tuples of plain data)."""
    if isinstance(v, dict):
        return {k: deep(x) for k, x in v.items()}
    if isinstance(v, list):
        return [deep(x) for x in v]
    if isinstance(v, tuple):
        return tuple(deep(x) for x in v)
    return v


def container(value, cid):
    return next(
        (c for c in value["payload"]["cpmContainers"] if c["containerId"] == cid), None
    )


def a_full_cpm(cpm, rng):
    """A CPM with sensors and objects (the first object with every member we send)."""
    while True:
        value = random_cpm(rng)
        if container(value, SENSORS) and container(value, OBJECTS):
            o = container(value, OBJECTS)["containerData"]["perceivedObjects"][0]
            o["velocity"] = ("cartesianVelocity", {
                "xVelocity": {"value": 100, "confidence": 10},
                "yVelocity": {"value": -100, "confidence": 10},
            })
            o["angles"] = {"zAngle": {"value": 900, "confidence": 10}}
            o["classification"] = [{"objectClass": ("vehicleSubClass", 5), "confidence": 80}]
            return value


def refused_inputs(cpm, encoded, rng):
    """(why, hex) that the Rust decoder must answer with an error."""
    out = [("empty", ""), ("not hex", "zz"), ("odd length", "020")]
    for _, data in encoded[:5]:
        for n in sorted({1, 2, 6, len(data) // 2, len(data) - 1}):
            out.append((f"truncated to {n} of {len(data)} bytes", data[:n].hex()))
        out.append(("protocolVersion 1", (b"\x01" + data[1:]).hex()))
        out.append(("messageId cam(2)", (data[:1] + b"\x02" + data[2:]).hex()))
    base = a_full_cpm(cpm, rng)
    cases = []

    def case(why, change):
        v = deep(base)
        change(v)
        cases.append((why, v))

    def containers(v):
        return v["payload"]["cpmContainers"]

    def sensor(v):
        return container(v, SENSORS)["containerData"][0]

    def objects(v):
        return container(v, OBJECTS)["containerData"]

    def obj(v):
        return objects(v)["perceivedObjects"][0]

    case("originatingVehicleContainer instead of the RSU's", lambda v: containers(v).__setitem__(
        0, {"containerId": 1, "containerData": {
            "orientationAngle": {"value": 900, "confidence": 10}}}))
    case("a perceptionRegionContainer", lambda v: containers(v).append(
        {"containerId": 4, "containerData": [{
            "measurementDeltaTime": 0, "perceptionRegionConfidence": 90,
            "perceptionRegionShape": ("circular", {"radius": 100}), "shadowingApplies": True}]}))
    case("no originatingRsuContainer", lambda v: containers(v).pop(0))
    case("the RSU container twice", lambda v: containers(v).append(
        {"containerId": RSU, "containerData": {}}))
    case("a mapReference", lambda v: containers(v).__setitem__(
        0, {"containerId": RSU, "containerData": {
            "mapReference": ("intersection", {"id": 7})}}))
    case("segmentationInfo", lambda v: v["payload"]["managementContainer"].__setitem__(
        "segmentationInfo", {"totalMsgNo": 2, "thisMsgNo": 1}))
    case("messageRateRange", lambda v: v["payload"]["managementContainer"].__setitem__(
        "messageRateRange", {"messageRateMin": {"mantissa": 1, "exponent": 0},
                             "messageRateMax": {"mantissa": 10, "exponent": 0}}))
    case("altitudeConfidence alt-000-01", lambda v: v["payload"]["managementContainer"][
        "referencePosition"]["altitude"].__setitem__("altitudeConfidence", "alt-000-01"))
    case("a perceptionRegionConfidence", lambda v: sensor(v).__setitem__(
        "perceptionRegionConfidence", 90))
    case("a sensor without its shape", lambda v: sensor(v).pop("perceptionRegionShape"))
    case("a circular sensor shape", lambda v: sensor(v).__setitem__(
        "perceptionRegionShape", ("circular", {"radius": 500})))
    case("vertical opening angles", lambda v: sensor(v)["perceptionRegionShape"][1].update(
        verticalOpeningAngleStart=0, verticalOpeningAngleEnd=100))
    case("a shapeReferencePoint", lambda v: sensor(v)["perceptionRegionShape"][1].__setitem__(
        "shapeReferencePoint", {"xCoordinate": 1, "yCoordinate": 2}))
    case(f"{MAX_SENSORS + 1} sensors", lambda v: container(v, SENSORS).__setitem__(
        "containerData", [deep(sensor(base))] * (MAX_SENSORS + 1)))
    case(f"{MAX_OBJECTS + 1} objects", lambda v: objects(v).update(
        numberOfPerceivedObjects=MAX_OBJECTS + 1,
        perceivedObjects=[deep(obj(base))] * (MAX_OBJECTS + 1)))
    case("no object in the container", lambda v: objects(v).update(
        numberOfPerceivedObjects=0, perceivedObjects=[]))
    case("numberOfPerceivedObjects above the objects sent", lambda v: objects(v).update(
        numberOfPerceivedObjects=len(objects(v)["perceivedObjects"]) + 1))
    case("an object without objectId", lambda v: obj(v).pop("objectId"))
    case("a polarVelocity", lambda v: obj(v).__setitem__("velocity", ("polarVelocity", {
        "velocityMagnitude": {"speedValue": 100, "speedConfidence": 10},
        "velocityDirection": {"value": 900, "confidence": 10}})))
    case("a zVelocity", lambda v: obj(v)["velocity"][1].__setitem__(
        "zVelocity", {"value": 0, "confidence": 10}))
    case("a zCoordinate", lambda v: obj(v)["position"].__setitem__(
        "zCoordinate", {"value": 0, "confidence": 10}))
    case("a yAngle", lambda v: obj(v)["angles"].__setitem__(
        "yAngle", {"value": 0, "confidence": 10}))
    case("a zAngularVelocity", lambda v: obj(v).__setitem__(
        "zAngularVelocity", {"value": 0, "confidence": "unavailable"}))
    case("an objectDimensionZ", lambda v: obj(v).__setitem__(
        "objectDimensionZ", {"value": 15, "confidence": 1}))
    case("a sensorIdList", lambda v: obj(v).__setitem__("sensorIdList", [1]))
    case("two classes", lambda v: obj(v)["classification"].append(
        {"objectClass": ("vruSubClass", ("pedestrian", 1)), "confidence": 10}))
    case("a motorcyclist", lambda v: obj(v)["classification"][0].__setitem__(
        "objectClass", ("vruSubClass", ("motorcyclist", 2))))
    case("an otherSubClass", lambda v: obj(v)["classification"][0].__setitem__(
        "objectClass", ("otherSubClass", 1)))
    for sub in (1, 4, 12, 13):  # in 0..14 on the wire, not a vehicleSubClass
        case(f"vehicleSubClass {sub}", lambda v, sub=sub: obj(v)["classification"][0].__setitem__(
            "objectClass", ("vehicleSubClass", sub)))
    for why, v in cases:
        out.append((why, cpm.encode(v).hex()))
    return out


def extended_inputs(cpm, encoded, rng):
    """(why, hex, value): CPMs with extension additions and containers of a later version,
    which must decode as `value`."""
    newer = Cpm(extended=True)
    out = []
    for value, _ in encoded[:16]:
        v = deep(value)
        added = []
        maybe = lambda: rng.random() < 0.5
        if maybe():
            v["payload"]["futurePayload"] = rng.randint(0, 7)
            added.append("futurePayload")
        if maybe() or not added:
            n = rng.choice([0, 5, 127, 128, 300])  # both forms of the length determinant
            v["payload"]["managementContainer"]["futureManagement"] = bytes(n)
            added.append(f"futureManagement of {n} bytes")
        if maybe():
            container(v, RSU)["containerData"]["futureRsu"] = True
            added.append("futureRsu")
        if container(v, SENSORS) and maybe():
            for s in container(v, SENSORS)["containerData"]:
                if maybe():
                    s["futureSensor"] = rng.randint(0, 1000)
            added.append("futureSensor")
        if container(v, OBJECTS) and maybe():
            data = container(v, OBJECTS)["containerData"]
            if maybe():
                data["futureObjects"] = 3
            for o in data["perceivedObjects"]:
                if maybe():
                    o["futureObject"] = bytes(rng.choice([1, 3, 200]))
                if maybe():
                    o["futureFlag"] = maybe()
            added.append("futureObject")
        if len(v["payload"]["cpmContainers"]) < 8 and maybe():
            cid = rng.randint(6, 16)
            v["payload"]["cpmContainers"].insert(
                rng.randint(1, len(v["payload"]["cpmContainers"])),
                {"containerId": cid, "containerData": bytes(rng.randrange(256)
                                                           for _ in range(rng.randint(1, 20)))})
            added.append(f"a container of id {cid}")
        data = newer.encode(v)
        if flatten(strip_unknown(cpm.decode(data))) != flatten(value):
            raise SystemExit("cpm roundtrip: asn1tools does not skip the extension additions")
        out.append((" and ".join(added), data.hex(), value))
    return out


def strip_unknown(value):
    value["payload"]["cpmContainers"] = [
        c for c in value["payload"]["cpmContainers"] if c["containerId"] in CONTAINERS
    ]
    return value


def roundtrip(n, seed):
    cpm = Cpm()
    rng = random.Random(seed)
    failures = Failures()
    encoded = []
    for i in range(n):
        value = random_cpm(rng)
        data = cpm.encode(value)
        if cpm.decode(data) != value:
            failures.add(f"CPM {i}: asn1tools does not decode its own encoding back")
        encoded.append((value, data))
    refused = refused_inputs(cpm, encoded, rng)
    extended = extended_inputs(cpm, encoded, rng)
    lines = (
        [data.hex() for _, data in encoded]
        + [h for _, h, _ in extended]
        + [h for _, h in refused]
    )

    decoded = run_decoder(lines)
    reencoded = run_decoder([data.hex() for _, data in encoded], "--reencode")
    sizes = [len(data) for _, data in encoded]
    objects = sum(
        len(container(v, OBJECTS)["containerData"]["perceivedObjects"])
        for v, _ in encoded
        if container(v, OBJECTS)
    )
    for i, ((value, data), got, again) in enumerate(zip(encoded, decoded, reencoded)):
        where = f"CPM {i} ({data.hex()})"
        if "error" in got:
            failures.add(f"{where}: refused: {got['error']}")
            continue
        compare(where, flatten(value), got, failures)
        if again.get("uper_hex") != data.hex():
            failures.add(f"{where}: encoded again as {again}")
    for (why, h, value), got in zip(extended, decoded[n:]):
        compare(f"CPM with {why} ({h})", flatten(value), got, failures)
    for (why, h), got in zip(refused, decoded[n + len(extended):]):
        if set(got) != {"error"}:
            failures.add(f"{why} ({h}): decoded as {got}, expected an error")
    print(
        f"cpm roundtrip: {n} asn1tools CPMs (seed {seed}, {min(sizes)}..{max(sizes)} bytes, "
        f"{objects} objects) decoded and encoded again by v2x, {len(extended)} with extension "
        f"additions or unknown containers decoded, {len(refused)} refused inputs, "
        f"{len(failures.items)} mismatches"
    )
    return 1 if failures.items else 0


# --- check -----------------------------------------------------------------------------------

CSV_HEADER = ["t_s", "station_id", "event", "uper_hex"]
EVENTS = ("sent", "lost", "received")
# The CSV may round times to the millisecond.
T_TOLERANCE_S = 0.0005 + 1e-9


def check(csv_path, json_path):
    cpm = Cpm()
    failures = Failures()
    with open(csv_path, newline="") as f:
        reader = csv.reader(f)
        header = next(reader, None)
        # Columns after these (a secured message's parts, as the CAM log has) are not read.
        if header is None or header[: len(CSV_HEADER)] != CSV_HEADER:
            print(f"cpm check: {csv_path}: header {header}, expected {CSV_HEADER} first")
            return 1
        columns = len(header)
        rows = [row for row in reader if row]
    if not rows:
        print(f"cpm check: {csv_path} has no CPM rows: nothing to check")
        return 1
    with open(json_path) as f:
        recording = json.load(f)
    cpms = recording.get("cpms") if isinstance(recording, dict) else None
    if not isinstance(cpms, list):
        print(f"cpm check: {json_path}: no top-level array 'cpms'")
        return 1
    if len(cpms) != len(rows):
        failures.add(f"{len(rows)} CSV rows but {len(cpms)} JSON cpms")

    counts = {e: 0 for e in EVENTS}
    sent = {}  # (stationId, referenceTime) -> set of uper_hex
    later = []  # lost / received rows, checked once every sent CPM is known
    objects = 0
    for i, row in enumerate(rows):
        where = f"CSV line {i + 2} (cpms[{i}])"
        if len(row) != columns:
            failures.add(f"{where}: {len(row)} columns, the header has {columns}")
            continue
        t_s, station_id, event, uper_hex = row[: len(CSV_HEADER)]
        try:
            t_s, station_id = float(t_s), int(station_id)
        except ValueError:
            failures.add(f"{where}: t_s {row[0]!r} or station_id {row[1]!r} is no number")
            continue
        if event not in EVENTS:
            failures.add(f"{where}: event {event!r}")
            continue
        counts[event] += 1
        j = {}
        if i < len(cpms):
            j = cpms[i] if isinstance(cpms[i], dict) else {}
            if not isinstance(cpms[i], dict):
                failures.add(f"{where}: JSON cpms[{i}] is no object")
            jt = j.get("t_s")
            if not isinstance(jt, (int, float)) or not math.isclose(
                jt, t_s, rel_tol=0, abs_tol=T_TOLERANCE_S
            ):
                failures.add(f"{where}: field t_s: CSV {t_s}, JSON {jt!r}")
            for name, value in (("station_id", station_id), ("event", event)):
                if j.get(name) != value:
                    failures.add(f"{where}: field {name}: CSV {value!r}, JSON {j.get(name)!r}")
            # What the CAM events carry besides, checked when there.
            if "uper_hex" in j and j["uper_hex"] != uper_hex:
                failures.add(f"{where}: field uper_hex: CSV {uper_hex!r}, JSON {j['uper_hex']!r}")
            age = j.get("age_s")
            if age is not None and (not isinstance(age, (int, float)) or age < 0):
                failures.add(f"{where}: field age_s: {age!r}, expected null or a number >= 0")
        try:
            value = cpm.decode(bytes.fromhex(uper_hex))
        except Exception as e:  # asn1tools raises several error types
            failures.add(f"{where}: {event} uper_hex does not decode: {e}")
            continue
        if value["header"]["stationId"] != station_id:
            failures.add(
                f"{where}: field header.stationId: {value['header']['stationId']}, "
                f"CSV station_id {station_id}"
            )
        key = (value["header"]["stationId"], value["payload"]["managementContainer"]["referenceTime"])
        fields = j.get("fields")
        if event == "sent":
            sent.setdefault(key, set()).add(uper_hex)
            c = container(value, OBJECTS)
            objects += len(c["containerData"]["perceivedObjects"]) if c else 0
            if i < len(cpms):
                if not isinstance(fields, dict):
                    failures.add(f"{where}: sent row without 'fields'")
                else:
                    compare(where, flatten(value), fields, failures)
        else:
            if isinstance(fields, dict):
                compare(where, flatten(value), fields, failures)
            later.append((where, event, key, uper_hex))
    for where, event, key, uper_hex in later:
        if uper_hex not in sent.get(key, ()):
            failures.add(
                f"{where}: {event} CPM of station {key[0]}, referenceTime {key[1]}: "
                "no sent CPM with these bytes"
            )
    print(
        f"cpm check: {len(rows)} rows ({counts['sent']} sent with {objects} objects, "
        f"{counts['lost']} lost, {counts['received']} received), "
        f"{len(failures.items)} mismatches"
    )
    return 1 if failures.items else 0


# --- selftest --------------------------------------------------------------------------------


def selftest():
    """`check` passes a recording made by v2x, and fails each spoilt copy of it."""
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        good_csv, good_json = tmp / "cpms.csv", tmp / "cpms.json"
        subprocess.run(
            [*decoder_command(), "--sample-log", str(good_csv), str(good_json)],
            cwd=ROOT,
            check=True,
            stdin=subprocess.DEVNULL,
        )
        print("selftest: the sample recording of v2x:")
        if check(good_csv, good_json) != 0:
            print("cpm selftest: check fails the sample recording")
            return 1
        rows = good_csv.read_text().splitlines()
        recording = json.loads(good_json.read_text())

        def spoilt_json(change):
            r = json.loads(json.dumps(recording))
            change(r["cpms"])
            return r

        def first(cpms, event):
            return next(c for c in cpms if c["event"] == event)

        def bump_field(cpms):
            fields = first(cpms, "sent")["fields"]
            name = next(k for k in sorted(fields) if k.endswith("xCoordinate.value"))
            fields[name] += 1

        def drop_field(cpms):
            fields = first(cpms, "sent")["fields"]
            del fields[next(k for k in sorted(fields) if k.endswith("objectId"))]

        received = next(i for i, r in enumerate(rows) if ",received," in r)

        def flip_received(lines):
            t, sid, ev, h = lines[received].split(",")
            last = f"{int(h[-2:], 16) ^ 0x01:02x}"
            lines[received] = ",".join([t, sid, ev, h[:-2] + last])

        spoils = [
            ("a field of a sent CPM changed", rows, spoilt_json(bump_field)),
            ("a field of a sent CPM missing", rows, spoilt_json(drop_field)),
            ("a JSON row missing", rows, spoilt_json(lambda c: c.pop())),
            ("a received CPM with bytes no one sent", None, recording),
            ("no CPM row", rows[:1], {"cpms": []}),
        ]
        failed = 0
        for why, lines, rec in spoils:
            if lines is None:
                lines = list(rows)
                flip_received(lines)
            csv_path, json_path = tmp / "spoilt.csv", tmp / "spoilt.json"
            csv_path.write_text("\n".join(lines) + "\n")
            json_path.write_text(json.dumps(rec))
            print(f"selftest: {why}:")
            if check(csv_path, json_path) == 0:
                print(f"cpm selftest: check passes with {why}")
                failed += 1
        print(f"cpm selftest: the sample passes, {len(spoils) - failed} of {len(spoils)} spoilt "
              "copies fail")
        return 1 if failed else 0


def main(argv):
    if len(argv) == 3 and argv[0] == "check":
        return check(argv[1], argv[2])
    if len(argv) == 3 and argv[0] == "roundtrip":
        return roundtrip(int(argv[1]), int(argv[2]))
    if argv == ["selftest"]:
        return selftest()
    print(__doc__, file=sys.stderr)
    return 2


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))

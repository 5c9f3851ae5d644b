#!/usr/bin/env python3
"""Eclipse Cyclone DDS peer for aerofed's interop tests.

The wire types are built at run time *from the IDL files* in idl/aerofed_msgs/msg
(a small strict parser for the subset aerofed uses, turned into cyclonedds.idl
dataclasses); nothing is hand-copied. Cyclone's wheel bundles no idlc, and the
Debian idlc cannot load the wheel's Python backend, so `idlc -l py` is not an
option here.

Commands (one JSON object per line on stdout):

  sub  TYPE --topic T --expect N   subscribe; report every sample and dispose;
                                   exit 0 once N instances were seen and disposed
                                   (with --until-samples M: once M samples arrived,
                                   for unkeyed topics such as the ROS mirrors; with
                                   --stay: report until --timeout, exit 0)
  pub  TYPE --topic T --samples J  publish the JSON samples J every --period s;
                                   on the stdin line "dispose" dispose them all
                                   (repeatedly); exit at stdin EOF
  fly  Aircraft --samples J        an external controller of an aircraft federate:
                                   subscribe to rt/fom/aircraft and rt/fom/flight_data,
                                   report them; after --after aircraft samples publish
                                   the PilotInput J (one sample in the list) on
                                   rt/fom/pilot_input every --period s; exit 0 once the
                                   aircraft instance is disposed

Every run is bounded by --timeout seconds (exit code 3 on timeout).
"""

import argparse
import dataclasses
import json
import os
import re
import sys
import threading
import time

from cyclonedds.core import Policy, Qos
from cyclonedds.domain import DomainParticipant
from cyclonedds.idl import make_idl_struct
from cyclonedds.idl import types as T
from cyclonedds.idl.annotations import final
from cyclonedds.pub import DataWriter
from cyclonedds.sub import DataReader
from cyclonedds.topic import Topic
from cyclonedds.core import InstanceState
from cyclonedds.util import duration

START = time.monotonic()


def emit(event, **kw):
    kw["event"] = event
    kw["elapsed_s"] = round(time.monotonic() - START, 4)
    kw["wall_s"] = round(time.time(), 4)
    sys.stdout.write(json.dumps(kw) + "\n")
    sys.stdout.flush()


# ---------------------------------------------------------------- IDL parsing

TOKEN = re.compile(r"\s*(?:(//[^\n]*)|(/\*.*?\*/)|(#[^\n]*)|([A-Za-z_][A-Za-z0-9_]*)|(0[xX][0-9a-fA-F]+|\d+)|(::|[{};<>\[\],=@-]))", re.S)

PRIMS = {
    "boolean": bool,
    "octet": T.uint8,
    "char": T.char,
    "int8": T.int8,
    "uint8": T.uint8,
    "int16": T.int16,
    "uint16": T.uint16,
    "int32": T.int32,
    "uint32": T.uint32,
    "int64": T.int64,
    "uint64": T.uint64,
    "float": T.float32,
    "double": T.float64,
}


class IdlError(Exception):
    pass


def tokenize(path):
    src = open(path, encoding="utf-8").read()
    pos, toks, includes = 0, [], []
    while pos < len(src):
        if src[pos:].strip() == "":
            break
        m = TOKEN.match(src, pos)
        if not m:
            raise IdlError(f"{path}: cannot tokenize at {src[pos:pos + 30]!r}")
        pos = m.end()
        if m.group(1) or m.group(2):
            continue
        if m.group(3):
            d = m.group(3).strip()
            mi = re.fullmatch(r'#include\s+"([^"]+)"', d)
            if not mi:
                raise IdlError(f"{path}: unsupported directive {d!r}")
            includes.append(mi.group(1))
            continue
        if m.group(4):
            toks.append(("id", m.group(4)))
        elif m.group(5):
            toks.append(("int", int(m.group(5), 0)))
        else:
            toks.append(("p", m.group(6)))
    return toks, includes


class FileParser:
    def __init__(self, path):
        self.path = path
        self.toks, self.includes = tokenize(path)
        self.i = 0
        self.structs = []  # (modules, name, annotations, [(annotations, type, name)])

    def peek(self, k=0):
        return self.toks[self.i + k] if self.i + k < len(self.toks) else (None, None)

    def take(self, kind=None, value=None):
        t = self.peek()
        if t[0] is None or (kind and t[0] != kind) or (value is not None and t[1] != value):
            raise IdlError(f"{self.path}: expected {value or kind}, got {t[1]!r}")
        self.i += 1
        return t[1]

    def annotations(self):
        out = []
        while self.peek() == ("p", "@"):
            self.i += 1
            out.append(self.take("id"))
        return out

    def parse(self):
        self.definitions([], top=True)
        return self

    def definitions(self, modules, top=False):
        while True:
            if self.peek()[0] is None:
                if top:
                    return
                raise IdlError(f"{self.path}: missing }}")
            if self.peek() == ("p", "}") and not top:
                self.i += 1
                self.take("p", ";")
                return
            ann = self.annotations()
            word = self.take("id")
            if word == "module":
                name = self.take("id")
                self.take("p", "{")
                self.definitions(modules + [name])
            elif word == "struct":
                self.struct(modules, ann)
            elif word == "const":
                self.type_spec()
                self.take("id")
                self.take("p", "=")
                if self.peek() == ("p", "-"):
                    self.i += 1
                self.take("int")
                self.take("p", ";")
            else:
                raise IdlError(f"{self.path}: unsupported definition {word!r}")

    def struct(self, modules, ann):
        for a in ann:
            if a != "final":
                raise IdlError(f"{self.path}: unsupported struct annotation @{a}")
        name = self.take("id")
        self.take("p", "{")
        members = []
        while self.peek() != ("p", "}"):
            mann = self.annotations()
            for a in mann:
                if a != "key":
                    raise IdlError(f"{self.path}: unsupported member annotation @{a}")
            ty = self.type_spec()
            mname = self.take("id")
            dims = []
            while self.peek() == ("p", "["):
                self.i += 1
                dims.append(self.take("int"))
                self.take("p", "]")
            for d in reversed(dims):
                ty = ("array", ty, d)
            self.take("p", ";")
            members.append(("key" in mann, ty, mname))
        self.i += 1
        self.take("p", ";")
        self.structs.append((modules, name, members))

    def type_spec(self):
        w = self.take("id")
        if w in PRIMS:
            return ("prim", w)
        if w == "string":
            if self.peek() == ("p", "<"):
                self.i += 1
                n = self.take("int")
                self.take("p", ">")
                return ("string", n)
            return ("string", None)
        if w == "sequence":
            self.take("p", "<")
            elem = self.type_spec()
            bound = None
            if self.peek() == ("p", ","):
                self.i += 1
                bound = self.take("int")
            self.take("p", ">")
            return ("sequence", elem, bound)
        if w in ("long", "short", "unsigned", "wstring", "wchar", "any", "union", "enum"):
            raise IdlError(f"{self.path}: type {w!r} not supported by this peer")
        name = w
        while self.peek() == ("p", "::"):
            self.i += 1
            name += "::" + self.take("id")
        return ("named", name.split("::")[-1])


class IdlTypes:
    """All structs of a msg/ directory as cyclonedds dataclasses."""

    def __init__(self, msg_dir):
        self.defs = {}
        for f in sorted(os.listdir(msg_dir)):
            if f.endswith(".idl"):
                for modules, name, members in FileParser(os.path.join(msg_dir, f)).parse().structs:
                    self.defs[name] = (modules, members)
        self.classes = {}

    def py_type(self, ty):
        kind = ty[0]
        if kind == "prim":
            return PRIMS[ty[1]]
        if kind == "string":
            return str if ty[1] is None else T.bounded_str[ty[1]]
        if kind == "array":
            return T.array[self.py_type(ty[1]), ty[2]]
        if kind == "sequence":
            return T.sequence[self.py_type(ty[1])] if ty[2] is None else T.sequence[self.py_type(ty[1]), ty[2]]
        return self.cls(ty[1])

    def cls(self, name):
        if name in self.classes:
            return self.classes[name]
        if name not in self.defs:
            raise IdlError(f"unknown struct {name}")
        modules, members = self.defs[name]
        # ROS 2 DDS type name: pkg::msg::dds_::Name_
        typename = "::".join(modules + ["dds_", name + "_"])
        fields = {m[2]: self.py_type(m[1]) for m in members}
        keys = {m[2]: {"key": True} for m in members if m[0]}
        c = final(make_idl_struct(name, typename, fields, field_annotations=keys or None))
        self.classes[name] = c
        return c

    def members(self, name):
        return self.defs[name][1]

    def from_json(self, name, obj):
        kw = {}
        for _, ty, mname in self.members(name):
            kw[mname] = self.value_from_json(ty, obj[mname])
        return self.cls(name)(**kw)

    def value_from_json(self, ty, v):
        if ty[0] == "named":
            return self.from_json(ty[1], v)
        if ty[0] in ("array", "sequence"):
            return [self.value_from_json(ty[1], x) for x in v]
        if ty[0] == "prim" and ty[1] in ("float", "double"):
            return float(v)
        return v

    def key_json(self, name, obj):
        d = dataclasses.asdict(obj)
        return {m[2]: d[m[2]] for m in self.members(name) if m[0]}


# ---------------------------------------------------------------- commands

def qos(reliable, depth):
    return Qos(
        Policy.Reliability.Reliable(max_blocking_time=duration(milliseconds=100)) if reliable else Policy.Reliability.BestEffort,
        Policy.Durability.Volatile,
        Policy.History.KeepLast(depth),
        # RustDDS speaks XCDR1 only.
        Policy.DataRepresentation(use_cdrv0_representation=True),
    )


def cmd_sub(args, types):
    cls = types.cls(args.type)
    dp = DomainParticipant(args.domain)
    topic = Topic(dp, args.topic, cls)
    reader = DataReader(dp, topic, qos=qos(args.reliable, max(2 * args.expect, 8)))
    emit("ready", type=cls.__idl_typename__ if hasattr(cls, "__idl_typename__") else args.type)
    seen, disposed = set(), set()
    samples = 0
    key_of_handle = {}  # a dispose arrives as an invalid sample: find its key by instance handle
    deadline = START + args.timeout
    while time.monotonic() < deadline:
        for s in reader.take(N=64):
            info = s.sample_info
            if info.valid_data:
                key = json.dumps(types.key_json(args.type, s), sort_keys=True)
                key_of_handle[info.instance_handle] = key
                seen.add(key)
                samples += 1
                emit("sample", value=dataclasses.asdict(s))
                # A dispose that arrives while a sample of the instance is still unread
                # does not make an invalid sample: it marks that sample's instance state.
                if info.instance_state != InstanceState.Alive:
                    disposed.add(key)
                    emit("dispose", key=json.loads(key), no_writers=info.instance_state == InstanceState.NotAliveNoWriters)
            elif info.instance_state != InstanceState.Alive:
                key = key_of_handle.get(info.instance_handle)
                if key is None:
                    emit("unknown_dispose", handle=info.instance_handle)
                    continue
                disposed.add(key)
                emit("dispose", key=json.loads(key), no_writers=info.instance_state == InstanceState.NotAliveNoWriters)
        if args.until_samples and samples >= args.until_samples:
            emit("done", samples=samples)
            return 0
        if not args.until_samples and not args.stay and len(seen) >= args.expect and seen <= disposed:
            emit("done", instances=len(seen))
            return 0
        time.sleep(0.005)
    emit("timeout", seen=len(seen), disposed=len(disposed))
    return 0 if args.stay else 3


def cmd_pub(args, types):
    cls = types.cls(args.type)
    samples = [types.from_json(args.type, o) for o in json.loads(args.samples)]
    dp = DomainParticipant(args.domain)
    topic = Topic(dp, args.topic, cls)
    writer = DataWriter(dp, topic, qos=qos(True, max(2 * len(samples), 8)))
    state = {"dispose": False, "eof": False}

    def stdin_reader():
        for line in sys.stdin:
            if line.strip() == "dispose":
                state["dispose"] = True
        state["eof"] = True

    threading.Thread(target=stdin_reader, daemon=True).start()
    emit("ready", samples=len(samples))
    deadline = START + args.timeout
    sent = 0
    while time.monotonic() < deadline and not state["eof"]:
        for s in samples:
            if state["dispose"]:
                writer.dispose(s)
            else:
                writer.write(s)
            sent += 1
        time.sleep(args.period)
    emit("stopped", writes=sent, eof=state["eof"])
    return 0 if state["eof"] else 3


def cmd_fly(args, types):
    aircraft_cls = types.cls("Aircraft")
    fd_cls = types.cls("FlightData")
    pilot_cls = types.cls("PilotInput")
    pilot = [types.from_json("PilotInput", o) for o in json.loads(args.samples)]
    dp = DomainParticipant(args.domain)
    a_reader = DataReader(dp, Topic(dp, "rt/fom/aircraft", aircraft_cls), qos=qos(False, 64))
    f_reader = DataReader(dp, Topic(dp, "rt/fom/flight_data", fd_cls), qos=qos(False, 64))
    p_writer = DataWriter(dp, Topic(dp, "rt/fom/pilot_input", pilot_cls), qos=qos(True, 8))
    emit("ready")
    seen_aircraft = 0
    handles = {}
    last_pub = 0.0
    deadline = START + args.timeout
    while time.monotonic() < deadline:
        for s in a_reader.take(N=64):
            info = s.sample_info
            if info.valid_data:
                seen_aircraft += 1
                handles[info.instance_handle] = True
                emit("aircraft", value=dataclasses.asdict(s))
                # A dispose arriving while a sample is unread marks that sample instead
                # of making an invalid one.
                if info.instance_state != InstanceState.Alive:
                    emit("dispose", topic="aircraft")
                    return 0
            elif info.instance_state != InstanceState.Alive and info.instance_handle in handles:
                emit("dispose", topic="aircraft")
                return 0
        for s in f_reader.take(N=64):
            if s.sample_info.valid_data:
                emit("flight_data", value=dataclasses.asdict(s))
        now = time.monotonic()
        if pilot and seen_aircraft >= args.after and now - last_pub >= args.period:
            for p in pilot:
                p_writer.write(p)
            if last_pub == 0.0:
                emit("pilot_input_sent")
            last_pub = now
        time.sleep(0.002)
    emit("timeout", aircraft=seen_aircraft)
    return 3


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("command", choices=["sub", "pub", "types", "fly"])
    ap.add_argument("type")
    ap.add_argument("--idl-dir", required=True)
    ap.add_argument("--domain", type=int, required=True)
    ap.add_argument("--topic")
    ap.add_argument("--expect", type=int, default=1)
    ap.add_argument("--until-samples", type=int, default=0, help="sub: exit once this many samples arrived")
    ap.add_argument("--reliable", action="store_true", help="RELIABLE reader (default BEST_EFFORT)")
    ap.add_argument("--stay", action="store_true", help="sub: report until --timeout (exit 0), even after every instance was disposed")
    ap.add_argument("--samples", default="[]")
    ap.add_argument("--period", type=float, default=0.1)
    ap.add_argument("--timeout", type=float, default=30.0)
    ap.add_argument("--after", type=int, default=30, help="fly: aircraft samples to see before sending the pilot input")
    args = ap.parse_args()
    types = IdlTypes(args.idl_dir)
    if args.command == "types":
        cls = types.cls(args.type)
        emit("types", typename=args.type, fields=list(cls.__annotations__))
        return 0
    if args.command == "fly":
        return cmd_fly(args, types)
    return cmd_sub(args, types) if args.command == "sub" else cmd_pub(args, types)


if __name__ == "__main__":
    sys.exit(main())

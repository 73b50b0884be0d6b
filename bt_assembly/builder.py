"""One builder for both tree formats: read the files (with includes), check every node and
port strictly, expand subtrees, and build the py_trees tree.

Strictness: malformed files, unknown node types and ports (with a did-you-mean), missing
required ports, wrong types or units, duplicate sibling names, missing or cyclic includes and
cyclic subtrees are all refused with a :class:`TreeError` naming file, line, node path and
port. Nothing is executed while loading; a tree can be loaded with no HAL.

Subtrees: a call's port values are substituted where the subtree's nodes write ``{port}``;
other ``{key}`` entries inside a subtree are local to that call (blackboard namespace = the
call's node path), and ``{/key}`` is always the global entry.
"""

from __future__ import annotations

import copy
import os
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Optional

import py_trees
from py_trees.common import Status
import yaml

from hal.types import Pose

from .errors import TreeError, did_you_mean
from .paths import find_include
from .ports import Port, PortValueError, Ref, Vector, convert, parse_ref
from .bounded import MAX_FILES, MAX_TREE_DEPTH, MAX_TREE_NODES
from .registry import CONTROL_PORTS, UNSUPPORTED_BTCPP, NodeType, all_node_types
from .script import Script, ScriptError
from .treefile import CONDITION_ATTRS, COMPOSITES, CONTROL_TAGS, PRE_CONDITIONS, Doc, NodeSpec, PortDecl, SubtreeDef, read_file

#: a blackboard entry read by a script (any type)
SCRIPT_PORT = Port(data_type=object, required=False, description="read by a script")
#: nodes whose SKIPPED (BehaviorTree.CPP) is told to the parent as this status here
SKIP_AS = {"sequence": "SUCCESS", "reactive_sequence": "SUCCESS", "sequence_with_memory": "SUCCESS",
           "fallback": "FAILURE", "selector": "FAILURE",
           "reactive_fallback": "FAILURE", "parallel": "SUCCESS"}
SKIP_HINT = ("the project has no SKIPPED status: a node that may be skipped (_skipIf, _while, run_once "
             "then_skip, precondition else=SKIPPED) must be a child of a sequence (skipped counts as "
             "success: the sequence moves on), a fallback (as failure: it moves on) or a parallel with "
             "a negative success_count")


@dataclass(frozen=True)
class Scope:
    """Where a tree's ``{key}`` lives: ``ns`` (a subtree call's path); with ``parent`` (a call
    with _autoremap) keys not starting with '_' are the caller's (BehaviorTree.CPP's
    Blackboard autoremapping)."""

    ns: str
    parent: Optional["Scope"] = None

    def key(self, k: str) -> str:
        if k.startswith("/"):
            return k
        if self.parent is not None and not k.startswith("_"):
            return self.parent.key(k)
        return f"{self.ns}/{k}"

_UNIT_SUFFIX = [("_mps2", "m/s^2"), ("_radps", "rad/s"), ("_mps", "m/s"), ("_nm", "Nm"), ("_rad", "rad"),
                ("_m", "m"), ("_s", "s"), ("_n", "N")]


def decl_port(name: str, decl: PortDecl) -> Port:
    """A subtree port as a typed Port (the unit from the name's suffix: dz_m is in metres)."""
    t = {"Pose": Pose, "float": float, "int": int, "bool": bool, "str": str, "list": Vector}[decl.type_name]
    unit = next((u for suffix, u in _UNIT_SUFFIX if name.endswith(suffix)), "") if t in (float, Vector) else ""
    return Port(data_type=t, required=decl.default is None, description=decl.doc, unit=unit)


@dataclass
class Library:
    """The main document and every subtree reachable through includes."""

    main: Doc
    docs: list[Doc]
    subtrees: dict[str, SubtreeDef]


def load_library(path: Path) -> Library:
    docs: list[Doc] = []
    subtrees: dict[str, SubtreeDef] = {}

    def visit(p: Path, stack: list[str], via: Optional[tuple[str, Optional[int]]]) -> Doc:
        key = str(p.resolve())
        if key in stack:
            chain = " -> ".join(Path(s).name for s in stack + [key])
            raise TreeError(f"cyclic include: {chain}", via[0] if via else str(p), via[1] if via else None)
        if not p.exists():
            raise TreeError((f"included file '{p}' does not exist" if via else f"tree file '{p}' does not exist"), via[0] if via else str(p), via[1] if via else None)
        if any(str(Path(d.path).resolve()) == key for d in docs):
            return next(d for d in docs if str(Path(d.path).resolve()) == key)
        if len(docs) >= MAX_FILES:
            raise TreeError(f"more than {MAX_FILES} files through includes; refused", via[0] if via else str(p),
                            via[1] if via else None)
        doc = read_file(p)
        docs.append(doc)
        for sid, sub in doc.subtrees.items():
            check_subtree_id(sid, sub)
            if sid in subtrees and subtrees[sid].file != sub.file:
                raise TreeError(f"subtree '{sid}' is defined twice (also in {subtrees[sid].file}:{subtrees[sid].line})",
                                sub.file, sub.line)
            subtrees[sid] = sub
        for inc, line in doc.includes:
            found, tried = find_include(inc, p.parent)  # next to the file, then the tree search path
            if found is None:
                raise TreeError(f"included file '{inc}' does not exist; looked in: " + ", ".join(map(str, tried)),
                                doc.path, line, hint="add a folder with --tree-path DIR or BT_ASSEMBLY_TREE_PATH")
            visit(found, stack + [key], (doc.path, line))
        return doc

    main = visit(path, [], None)
    if main.root is None and main.main_ref is not None:
        # BehaviorTree.CPP: main_tree_to_execute may name a tree of an included file, and a file
        # with one tree and no main_tree_to_execute runs that tree
        sub = subtrees.get(main.main_ref)
        if sub is None:
            raise TreeError(f"main_tree_to_execute='{main.main_ref}' names no <BehaviorTree> in this file or "
                            f"the files it includes{did_you_mean(main.main_ref, subtrees)}", main.path, main.line)
        main.root, main.tree_id, main.main_from_subtree = sub.root, sub.id, True
        main.meta = {**sub.meta, **main.meta}
    return Library(main, docs, subtrees)


def reserved_names() -> set[str]:
    """Names a subtree may not take: every built-in node type (YAML and XML spellings) and the
    XML structure tags, so a file (or an included one) cannot replace what a built-in means."""
    names = set(all_node_types())
    names |= set(CONTROL_TAGS.values()) | {"SubTree", "BehaviorTree", "root", "include", "TreeNodesModel"}
    return names


def check_subtree_id(sid: str, sub: SubtreeDef) -> None:
    if sid in reserved_names() or sid.lower() in {n.lower() for n in CONTROL_TAGS}:
        raise TreeError(f"subtree '{sid}' takes the name of a built-in node type; a subtree may not replace "
                        "a built-in (rename it)", sub.file, sub.line, node=sid)
    check_name(sid, sub.file, sub.line, "subtree id")


def check_name(name: str, file: Optional[str], line: Optional[int], what: str = "node name") -> None:
    """Node names and subtree ids: no '/' (paths use it), not empty, no control characters."""
    if not name or "/" in name or any(ord(c) < 32 for c in name) or name != name.strip():
        raise TreeError(f"{what} {name!r} is not allowed: names may not be empty, contain '/' (node paths use "
                        "it), control characters or leading/trailing spaces", file, line)


# ---------------------------------------------------------------------------------------
# Checking and typing


def _auto_name(ntype: str) -> str:
    return re.sub(r"(?<!^)(?=[A-Z])", "_", ntype).lower()


class Checker:
    """Checks specs against the node types and converts literal parameters to typed values."""

    def __init__(self, library: Library):
        self.lib = library
        self.types = all_node_types()

    def known_names(self) -> list[str]:
        return list(self.types) + list(self.lib.subtrees)

    def node_type(self, spec: NodeSpec, path: str) -> Optional[NodeType]:
        if spec.type in self.types:
            return self.types[spec.type]
        if spec.type in self.lib.subtrees:
            return None
        if spec.type in UNSUPPORTED_BTCPP:
            raise TreeError(f"BehaviorTree.CPP's {spec.type} is not supported here; write "
                            f"{UNSUPPORTED_BTCPP[spec.type]}", spec.file, spec.line, path, spec.type,
                            hint="docs/trees.md, 'Coming from BehaviorTree.CPP / Groot2', lists every construct")
        raise TreeError(f"unknown node type '{spec.type}'{did_you_mean(spec.type, self.known_names())} "
                        "('bt-assembly nodes' lists them)", spec.file, spec.line, path)

    def ports_of(self, spec: NodeSpec) -> dict[str, Port]:
        if spec.type in self.types:
            return self.types[spec.type].ports
        sub = self.lib.subtrees[spec.type]
        return {n: decl_port(n, d) for n, d in sub.ports.items()}

    def child_names(self, spec: NodeSpec, path: str) -> list[str]:
        """Unique names of the children (they form the node paths). Unnamed children are named
        after their type (move_abs, move_abs_2); two explicit equal names are refused in YAML and,
        as BehaviorTree.CPP allows them, numbered in XML (touch, touch_2)."""
        names, seen = [], {}
        for child in spec.children:
            explicit = child.name is not None
            if explicit:
                check_name(child.name, child.file, child.line)
            base = child.name if explicit else _auto_name(child.type)
            name = base
            if name in seen:
                if explicit and seen[name][1] and not child.file.lower().endswith(".xml"):
                    raise TreeError(f"duplicate node name '{name}' under '{path}' (also on line {seen[name][0]}): "
                                    "sibling names must be unique so node paths name one node",
                                    child.file, child.line, f"{path}/{name}", child.type)
                i = 2
                while f"{base}_{i}" in seen:
                    i += 1
                name = f"{base}_{i}"
            seen[name] = (child.line, explicit)
            names.append(name)
        return names

    def typed(self, spec: NodeSpec, path: str, shallow: bool = False) -> NodeSpec:
        """A copy of spec with its parameters checked and converted (references kept);
        ``shallow``: this node only, not its children."""
        ntype = self.node_type(spec, path)
        ports = self.ports_of(spec)
        where = dict(file=spec.file, node=path, node_type=spec.type)
        params = {}
        for pname, raw in spec.params.items():
            line = spec.param_lines.get(pname, spec.line)
            if pname not in ports:
                keys = _structural_keys(spec.type, ntype)  # name, children, guard, do, child
                raise TreeError(f"is not a port of {spec.type}{did_you_mean(pname, [*ports, *keys])}",
                                line=line, port=pname, hint=_ports_hint(spec.type, ports, keys), **where)
            params[pname] = convert_param(raw, ports[pname], dict(where, line=line, port=pname))
        check = getattr(ntype.cls, "check_params", None) if ntype is not None else None
        if check is not None:
            try:
                check(params)
            except ValueError as exc:
                raise TreeError(str(exc), line=spec.line, **where) from None
        for pname, port in ports.items():
            if spec.autoremap:
                break  # BehaviorTree.CPP: the ports not given bind to the caller's entries
            if port.direction == "input" and port.required and port.default_value is None and pname not in params:
                raise TreeError(f"missing required port '{pname}' ({port.type_name}"
                                f"{', ' + port.unit if port.unit else ''}: {port.description})",
                                line=spec.line, hint=_ports_hint(spec.type, ports), **where)
        if ntype is not None and ntype.cls is None:
            params = self._control_params(spec, params, path)
        for key, src in spec.conditions.items():
            parse_script(src, dict(where, line=spec.line, port=key))
        if spec.type in ("Script", "ScriptCondition") and "code" in params:
            if not isinstance(params["code"], str):
                raise TreeError("takes the script itself, not a blackboard entry", port="code",
                                line=spec.param_lines.get("code", spec.line), **where)
            parse_script(params["code"], dict(where, line=spec.param_lines.get("code", spec.line), port="code"))
        if spec.type == "precondition" and isinstance(params.get("if"), str):
            parse_script(params["if"], dict(where, line=spec.param_lines.get("if", spec.line), port="if"))
        out = copy.copy(spec)
        out.params = params
        if shallow:
            return out
        if ntype is not None:
            self._check_arity(spec, ntype, path)
        names = self.child_names(spec, path)
        out.children = [self.typed(c, f"{path}/{n}") for c, n in zip(spec.children, names)]
        return out

    def _control_params(self, spec: NodeSpec, params: dict, path: str) -> dict:
        """BehaviorTree.CPP's port forms of the control nodes: a timeout in msec, a parallel's
        counts (the YAML shorthands duration_s and policy are converted, so XML gets msec and
        success_count/failure_count)."""
        where = dict(file=spec.file, line=spec.line, node=path, node_type=spec.type)
        params = dict(params)
        if spec.type == "timeout":
            if ("msec" in params) == ("duration_s" in params):
                raise TreeError("timeout needs msec (BehaviorTree.CPP's port) or duration_s, one of the two",
                                **where)
            if "duration_s" in params and not isinstance(params["duration_s"], Ref):
                params["msec"] = int(round(params.pop("duration_s") * 1000.0))
        if spec.type == "parallel" and "policy" in params:
            if "success_count" in params or "failure_count" in params:
                raise TreeError("parallel takes policy or success_count/failure_count, not both", **where)
            policy = params.pop("policy")
            params["success_count"], params["failure_count"] = (-1, 1) if policy == "all" else (1, -1)
        for pname in ("msec", "delay_msec"):
            v = params.get(pname)
            if isinstance(v, int) and v < 0:
                raise TreeError(f"{pname} cannot be negative, got {v}", port=pname, **where)
        for pname in ("num_attempts", "num_cycles"):
            v = params.get(pname)
            if isinstance(v, int) and v < -1:
                raise TreeError(f"{pname} is a count or -1 (forever), got {v}", port=pname, **where)
        return params

    def _check_arity(self, spec: NodeSpec, ntype: NodeType, path: str) -> None:
        n = len(spec.children)
        if spec.type in COMPOSITES and n == 0:
            raise TreeError(f"'{spec.type}' has no children", spec.file, spec.line, path)
        if spec.type in ("if_then_else", "while_do_else") and n not in (2, 3):
            raise TreeError(f"'{spec.type}' needs 2 or 3 children (the condition, then, else), has {n}",
                            spec.file, spec.line, path)
        if ntype.category in ("action", "condition", "perception"):
            if ntype.guarded and n != 1:
                raise TreeError(f"{spec.type} needs a guard child ('guard:' in YAML), e.g. "
                                "guard: {MaxForce: {limit_n: 5.0}}", spec.file, spec.line, path, spec.type)
            if not ntype.guarded and n:
                raise TreeError(f"{spec.type} takes no children or guard", spec.file, spec.line, path, spec.type)

    def check_all(self) -> dict[str, Any]:
        """Type every tree and subtree in the library (for validate/export)."""
        out: dict[str, Any] = {}
        for doc in self.lib.docs:
            if doc.root is not None:
                out[f"{doc.path}#{doc.tree_id}"] = self.typed(doc.root, doc.tree_id or "root")
            for sid, sub in doc.subtrees.items():
                for pname, decl in sub.ports.items():
                    if decl.default is not None:
                        convert_param(decl.default, decl_port(pname, decl),
                                      dict(file=sub.file, line=decl.line, node=sid, port=pname))
                out[f"{doc.path}#{sid}"] = self.typed(sub.root, sid)
        return out


def parse_script(src: str, where: dict) -> Script:
    try:
        return Script(src)
    except ScriptError as exc:
        raise TreeError(str(exc), **where) from None


def _ports_hint(ntype: str, ports: dict[str, Port], keys: tuple = ()) -> str:
    text = f"{ntype} ports: " + ", ".join(ports) if ports else f"{ntype} has no ports"
    return text + (f"; its other keys: {', '.join(keys)}" if keys else "")


def _structural_keys(ntype: str, nt: Optional[NodeType]) -> tuple:
    """The keys of a node's mapping that are not ports (so a typo in one is named)."""
    if ntype in COMPOSITES:
        return ("name", "children")
    if ntype == "until":
        return ("name", "guard", "do")
    if nt is not None and nt.category in ("decorator", "control") and ntype != "until":
        return ("name", "child")
    return ("name", "guard") if nt is not None and nt.guarded else ("name",)


#: what to write instead of text that BehaviorTree.CPP would pass to a node verbatim
INTERPOLATION_HINT = ("BehaviorTree.CPP reads a port value as a literal or one whole blackboard entry "
                      "'{key}' and passes other text verbatim; express offsets and signs with ports "
                      "(MoveAbs offset_z_m, MoveRel axis + distance_m / rotation_axis + angle_rad, "
                      "MaxDownForce force_n) or compute the entry in a Script")


def convert_param(raw: Any, port: Port, where: dict) -> Any:
    """A literal converted to the port's type; a '{key}' reference kept as a Ref.

    Text BehaviorTree.CPP would hand a node verbatim (``"-{key}"``, a list with an entry
    inside, ``"0;0;{dz_m}"``) is refused with the port that does the job instead."""
    ref = parse_ref(raw)
    if isinstance(raw, Ref):
        ref = raw
    if ref is not None:
        if ref.negate:
            raise TreeError(f"'{raw}' negates a blackboard entry", hint=INTERPOLATION_HINT, **where)
        return ref
    if (isinstance(raw, str) and "{" in raw and port.data_type is not str) or (
            isinstance(raw, list) and any(parse_ref(v) is not None or isinstance(v, Ref) for v in raw)):
        raise TreeError(f"{raw!r} puts a blackboard entry inside a value", hint=INTERPOLATION_HINT, **where)
    try:
        if isinstance(raw, str) and port.data_type is not str and "{" in raw:
            raise PortValueError(port.type_name, raw, "a blackboard entry is written '{key}' or '-{key}'")
        return convert(raw, port)
    except PortValueError as exc:
        raise TreeError(str(exc), **where) from None


# ---------------------------------------------------------------------------------------
# Building


@dataclass
class BuiltTree:
    root: py_trees.behaviour.Behaviour
    name: str
    file: str
    task: Optional[str]
    library: Library
    #: blackboard key -> (Port, where) for every entry a node reads
    reads: dict[str, tuple[Port, str]] = field(default_factory=dict)
    #: blackboard keys some node writes
    writes: set[str] = field(default_factory=set)
    nodes: dict[str, py_trees.behaviour.Behaviour] = field(default_factory=dict)
    #: blackboard key -> (file, line, node.port): where the user's file reads it
    read_sites: dict[str, tuple] = field(default_factory=dict)

    def node(self, path: str) -> py_trees.behaviour.Behaviour:
        return self.nodes[path]


class Builder:
    def __init__(self, library: Library, overrides: Optional[dict[str, dict[str, Any]]] = None):
        self.lib = library
        self.checker = Checker(library)
        self.overrides = {k: dict(v) for k, v in (overrides or {}).items()}
        self.used_overrides: set[tuple[str, str]] = set()
        self.reads: dict[str, tuple[Port, str]] = {}
        self.writes: set[str] = set()
        #: blackboard key -> (file, line, node.port) where the user's file first reads it
        self.read_sites: dict[str, tuple[str, Optional[int], str]] = {}
        self.nodes: dict[str, py_trees.behaviour.Behaviour] = {}
        self._ended_by: list[tuple[Any, str, NodeSpec]] = []
        self._count = 0

    # values ------------------------------------------------------------------------
    def _subst(self, value: Any, env: dict[str, Any], ns: "Scope") -> Any:
        if isinstance(value, Ref):
            if value.key in env:
                bound = env[value.key]
                if not value.negate:
                    return bound
                if isinstance(bound, Ref):
                    return Ref(bound.key, not bound.negate)
                if isinstance(bound, (int, float)) and not isinstance(bound, bool):
                    return -bound
                raise ValueError(f"cannot negate {bound!r}")
            return Ref(ns.key(value.key), value.negate)
        if isinstance(value, list):
            return [self._subst(v, env, ns) for v in value]
        return value

    # nodes -------------------------------------------------------------------------
    def build(self) -> BuiltTree:
        main = self.lib.main
        if main.root is None:
            what = ("name the tree to run with main_tree_to_execute=\"...\" on <root>"
                    if main.path.lower().endswith(".xml") else "run or build a file with 'tree:'")
            raise TreeError(f"this file defines only subtrees; {what}", main.path, 1)
        name = main.tree_id or "root"
        check_name(name, main.path, main.line, "tree name")
        root = self._node(main.root, name, env={}, ns=Scope(""), stack=[], parent=None)
        unused = [(p, port) for p, ports in self.overrides.items() for port in ports
                  if (p, port) not in self.used_overrides]
        if unused:
            p, port = unused[0]
            raise TreeError(f"--set {p}.{port}: no node '{p}' with that port in this tree"
                            f"{did_you_mean(p, self.nodes)}", main.path)
        self._resolve_ended_by()
        return BuiltTree(root, name, main.path, main.meta.get("task"), self.lib, self.reads, self.writes,
                         self.nodes, self.read_sites)

    def _node(self, spec: NodeSpec, path: str, env: dict, ns: "Scope", stack: list[str],
              parent: Optional[tuple[str, dict]] = None):
        self._count += 1
        if self._count > MAX_TREE_NODES:
            raise TreeError(f"the tree has more than {MAX_TREE_NODES} nodes once its subtrees are expanded; "
                            "refused", spec.file, spec.line, path)
        if path.count("/") >= MAX_TREE_DEPTH:
            raise TreeError(f"the tree is more than {MAX_TREE_DEPTH} levels deep once its subtrees are "
                            "expanded; refused", spec.file, spec.line, path)
        if spec.type in self.lib.subtrees:
            return self._subtree(spec, path, env, ns, stack, parent)
        typed = self.checker.typed(NodeSpec(spec.type, spec.name, self._apply_overrides(spec, path),
                                            [], spec.file, spec.line, spec.param_lines), path, shallow=True)
        ntype = self.checker.types[spec.type]
        names = self.checker.child_names(spec, path)
        try:
            params = {k: self._subst(v, env, ns) for k, v in typed.params.items()}
        except ValueError as exc:
            raise TreeError(str(exc), spec.file, spec.line, path, spec.type) from None
        params = {k: self._retype(v, ntype.ports[k], spec, path, k) for k, v in params.items()}
        self.checker._check_arity(spec, ntype, path)
        self._where = (spec, path, env, ns, parent)
        kids = [self._node(c, f"{path}/{n}", env, ns, stack, (spec.type, params))
                for c, n in zip(spec.children, names)]
        name = path.rsplit("/", 1)[-1]
        self._where = (spec, path, env, ns, parent)
        behaviour = self._make(spec, ntype, name, params, kids, path)
        if spec.type in ("Script", "ScriptCondition", "SetBlackboard", "UnsetBlackboard"):
            self._bind_script_node(behaviour, spec, params, path, env, ns)
        if spec.conditions:
            self._attach_conditions(behaviour, spec, path, env, ns, parent)
        self.nodes[path] = behaviour
        return behaviour

    # scripts -----------------------------------------------------------------------
    def _script_env(self, script: Script, owner: str, env: dict, ns: "Scope", where: str, extra=()):
        """A ScriptEnv with the script's names bound: a subtree port to what the call gave, '@name'
        to the root entry, any other name to the entry in this tree's (or call's) namespace."""
        from .control import ScriptEnv

        reads, assigned, created = script.names() if script is not None else (set(), set(), set())
        names = {}
        for nm in reads | assigned | created | set(extra):
            if nm.startswith("@"):
                names[nm] = ("key", "/" + nm[1:])
            elif nm in env:
                bound = env[nm]
                names[nm] = ("key", bound.key) if isinstance(bound, Ref) else ("const", bound)
            else:
                names[nm] = ("key", ns.key(nm))
        m = re.match(r"^(.*):(\d+|None) \((.*)\)$", where)
        site = (m.group(1), int(m.group(2)) if m.group(2).isdigit() else None, f"{m.group(3)} (script)") if m \
            else (where, None, where)
        for nm in reads - created:
            if names[nm][0] == "key":
                self.reads.setdefault(names[nm][1], (SCRIPT_PORT, where))
                self.read_sites.setdefault(names[nm][1], site)
        for nm in assigned | created:
            if names[nm][0] == "key":
                self.writes.add(names[nm][1])
            else:
                raise TreeError(f"the script '{script.src}' assigns '{nm}', a port of this subtree that the call "
                                f"gives as a literal ({names[nm][1]!r}); give it an entry instead, "
                                f"{nm}=\"{{{nm}}}\"", where.split(" (")[0].rsplit(":", 1)[0],
                                node=owner)
        return ScriptEnv(owner, names)

    def _bind_script_node(self, node, spec: NodeSpec, params: dict, path: str, env: dict, ns: "Scope") -> None:
        where = f"{spec.file}:{spec.line} ({path})"
        if spec.type in ("Script", "ScriptCondition"):
            node.script = Script(params["code"])
            node.env = self._script_env(node.script, path, env, ns, where)
            return
        port = "output_key" if spec.type == "SetBlackboard" else "key"
        key = params[port]
        if isinstance(key, Ref):  # output_key="{name}": the entry 'name'
            key = key.key if not key.key.startswith("/") else "@" + key.key[1:]
        elif "{" in str(key):
            raise TreeError(f"'{key}' is not an entry name", spec.file, spec.param_lines.get(port, spec.line),
                            path, spec.type, port)
        env_ = self._script_env(None, path, env, ns, where, extra=[str(key)])
        env_.names[port] = env_.names[str(key)]
        kind, k = env_.names[port]
        if kind == "key":
            self.writes.add(k)
        node.env = env_

    def _attach_conditions(self, node, spec: NodeSpec, path: str, env: dict, ns: "Scope", parent) -> None:
        from .control import attach_conditions

        where = f"{spec.file}:{spec.line} ({path})"
        pre, post = {}, {}
        for key, src in spec.conditions.items():
            script = Script(src)
            (pre if key in PRE_CONDITIONS else post)[key] = (script, self._script_env(script, path, env, ns, where))
        skip = None
        if "_skipIf" in pre or "_while" in pre:
            skip = self._skip_status(spec, path, parent, "_skipIf" if "_skipIf" in pre else "_while")
        attach_conditions(node, pre, post, skip)

    def _skip_status(self, spec: NodeSpec, path: str, parent, what: str) -> Status:
        ptype, pparams = parent if parent is not None else (None, {})
        ok = ptype in SKIP_AS and not (ptype == "parallel" and pparams.get("success_count", -1) >= 0)
        if not ok:
            under = f"under '{ptype}'" if ptype else "at the root of the tree"
            raise TreeError(f"{what} {under}: {SKIP_HINT}", spec.file, spec.line, path, spec.type)
        return Status[SKIP_AS[ptype]]

    def _apply_overrides(self, spec: NodeSpec, path: str, only: Optional[dict] = None) -> dict:
        """``spec``'s params with the --set values for ``path``; ``only``: just these ports (a
        subtree call takes its own ports; its root node, at the same path, the others)."""
        params = dict(spec.params)
        for port, raw in self.overrides.get(path, {}).items():
            if (only is not None and port not in only) or (only is None and (path, port) in self.used_overrides):
                continue
            params[port] = raw
            self.used_overrides.add((path, port))
        return params

    def _retype(self, value: Any, port: Port, spec: NodeSpec, path: str, pname: str) -> Any:
        where = dict(file=spec.file, line=spec.param_lines.get(pname, spec.line), node=path,
                     node_type=spec.type, port=pname)
        value = convert_param(value, port, where) if not isinstance(value, (Pose,)) else value
        refs = [value] if isinstance(value, Ref) else [v for v in value if isinstance(v, Ref)] \
            if isinstance(value, list) else []
        for ref in refs:
            item_port = port if isinstance(value, Ref) else Port(data_type=float, unit=port.unit)
            if port.direction == "output":
                self.writes.add(ref.key)
            else:
                self.read_sites.setdefault(ref.key, (spec.file, where["line"], f"{path}.{pname}"))
                site = self.read_sites[ref.key]
                self.reads.setdefault(ref.key, (item_port, f"{site[0]}:{site[1]} ({site[2]})"))
        if port.direction == "output" and not isinstance(value, Ref):
            raise TreeError("is an output: bind it to a blackboard entry, e.g. \"{my_pose}\"", **where)
        return value

    def _make(self, spec: NodeSpec, ntype: NodeType, name: str, params: dict, kids: list, path: str):
        from .control import (BtParallel, BtRepeat, Delay, EndedBy, HalTimeout, IfThenElse,
                               KeepRunningUntilFailure, Precondition, RetryUntilSuccessful, RunOnce,
                               Loop, ParallelAll, SequenceWithMemory, Switch, TryCatch, Until,
                               WhileDoElse)

        t = spec.type
        if ntype.cls is not None:
            if ntype.guarded:
                node = ntype.cls(name, kids[0], **params)
            else:
                node = ntype.cls(name, **params)
            if isinstance(node, EndedBy):
                self._ended_by.append((node, path, spec))
            return node
        refs = [k for k, v in params.items() if isinstance(v, Ref) and not t.startswith(("switch", "loop_"))]
        if refs:
            raise TreeError(f"'{t}' takes a literal here, not the blackboard entry {params[refs[0]]}",
                            spec.file, spec.param_lines.get(refs[0], spec.line), path, t, refs[0])
        p = {**{k: port.default_value for k, port in CONTROL_PORTS[t].items()}, **params}
        skip = None
        if (t == "run_once" and p["then_skip"]) or (t == "precondition" and p["else"] == "SKIPPED") or (
                t.startswith("loop_") and p["if_empty"] == "SKIPPED"):
            skip = self._skip_status(spec, path, self._where[4], f"{t} that may skip")
        if t in ("sequence", "reactive_sequence"):
            return py_trees.composites.Sequence(name, memory=(t == "sequence"), children=kids)
        if t in ("fallback", "selector", "reactive_fallback"):
            return py_trees.composites.Selector(name, memory=(t != "reactive_fallback"), children=kids)
        if t == "sequence_with_memory":
            return SequenceWithMemory(name, kids)
        if t == "if_then_else":
            return IfThenElse(name, kids)
        if t.startswith("switch"):
            n = int(t[len("switch"):])
            if len(kids) != n + 1:
                raise TreeError(f"'{t}' needs {n + 1} children ({n} cases, then the default), has {len(kids)}",
                                spec.file, spec.line, path, t)
            return Switch(name, kids, p["variable"], [p.get(f"case_{i}") for i in range(1, n + 1)])
        if t.startswith("loop_"):
            item = {"loop_int": int, "loop_double": float, "loop_bool": bool, "loop_string": str}[t]
            if_empty = skip if p["if_empty"] == "SKIPPED" else Status[p["if_empty"]]
            return Loop(name, kids[0], item, p["queue"], p["value"].key, if_empty)
        if t == "try_catch":
            if len(kids) < 2:
                raise TreeError(f"'{t}' needs at least 2 children (the try block, then the catch)",
                                spec.file, spec.line, path, t)
            return TryCatch(name, kids, catch_on_halt=p["catch_on_halt"])
        if t == "parallel_all":
            return ParallelAll(name, kids, max_failures=p["max_failures"])
        if t == "while_do_else":
            return WhileDoElse(name, kids)
        if t == "parallel":
            return BtParallel(name, kids, success_count=p["success_count"], failure_count=p["failure_count"])
        if t == "until":
            return Until(name, kids[0], kids[1], on_trip=p["on_trip"], on_complete=p["on_complete"])
        if t == "timeout":
            return HalTimeout(name, kids[0], p["msec"] / 1000.0)
        if t == "retry":
            return RetryUntilSuccessful(name, kids[0], num_attempts=p["num_attempts"])
        if t == "repeat":
            return BtRepeat(name, kids[0], num_cycles=p["num_cycles"])
        if t == "inverter":
            return py_trees.decorators.Inverter(name, kids[0])
        if t == "force_success":
            return py_trees.decorators.FailureIsSuccess(name, kids[0])
        if t == "force_failure":
            return py_trees.decorators.SuccessIsFailure(name, kids[0])
        if t == "keep_running_until_failure":
            return KeepRunningUntilFailure(name, kids[0])
        if t == "run_once":
            return RunOnce(name, kids[0], then_skip=p["then_skip"], skip_status=skip or Status.SUCCESS)
        if t == "delay":
            return Delay(name, kids[0], delay_msec=p["delay_msec"])
        if t == "precondition":
            env, ns = self._where[2], self._where[3]
            script = Script(p["if"])
            return Precondition(name, kids[0], script, self._script_env(script, path, env, ns,
                                                                        f"{spec.file}:{spec.line} ({path})"),
                                else_status=p["else"], skip_status=skip or Status.SUCCESS)
        raise TreeError(f"cannot build node type '{t}'", spec.file, spec.line, path)

    def _subtree(self, spec: NodeSpec, path: str, env: dict, ns: "Scope", stack: list[str], parent=None):
        sid = spec.type
        sub = self.lib.subtrees[sid]
        if sid in stack:
            chain = " -> ".join(stack + [sid])
            raise TreeError(f"cyclic subtree: {chain}", spec.file, spec.line, path, sid)
        ports = self.checker.ports_of(spec)
        call_env: dict[str, Any] = {}
        params = self._apply_overrides(spec, path, only=ports)
        root_ports = self.checker.ports_of(sub.root) if sub.root.type in self.checker.types else {}
        for port in self.overrides.get(path, {}):
            if port not in ports and port not in root_ports:
                raise TreeError(f"--set {path}.{port}: subtree call '{path}' ({sid}) has no port '{port}'"
                                f"{did_you_mean(port, [*ports, *root_ports])}", hint=_ports_hint(sid, ports))
        for pname, raw in params.items():
            line = spec.param_lines.get(pname, spec.line)
            if pname not in ports:
                raise TreeError(f"is not a port of subtree {sid}{did_you_mean(pname, ports)}", spec.file, line,
                                path, sid, pname, hint=_ports_hint(sid, ports))
            where = dict(file=spec.file, line=line, node=path, node_type=sid, port=pname)
            value = convert_param(raw, ports[pname], where)
            try:
                call_env[pname] = self._subst(value, env, ns)
            except ValueError as exc:
                raise TreeError(str(exc), **where) from None
            bound = call_env[pname]
            for ref in [bound] if isinstance(bound, Ref) else [v for v in bound if isinstance(v, Ref)] \
                    if isinstance(bound, list) else []:
                self.read_sites.setdefault(ref.key, (spec.file, line, f"{path}.{pname}"))
        for pname, decl in sub.ports.items():
            if pname not in call_env and spec.autoremap:
                # BehaviorTree.CPP: _autoremap binds the ports not given to the caller's entries
                call_env[pname] = Ref(ns.key(pname))
                if decl.direction != "input":
                    self.writes.add(ns.key(pname))
                continue
            if pname not in call_env:
                if decl.default is None:
                    raise TreeError(f"missing required subtree port '{pname}' ({decl.type_name})", spec.file,
                                    spec.line, path, sid, hint=_ports_hint(sid, ports))
                call_env[pname] = convert_param(decl.default, ports[pname],
                                                dict(file=sub.file, line=decl.line, node=sid, port=pname))
        # the subtree's root takes the call's name and place: pulley/insert/touch
        root = copy.copy(sub.root)
        root.name = path.rsplit("/", 1)[-1]
        node = self._node(root, path, call_env, Scope(f"/{path}", ns if spec.autoremap else None),
                          stack + [sid], parent)
        if spec.conditions:  # the call's _skipIf etc., evaluated where the call is
            self._attach_conditions(node, spec, path, env, ns, parent)
        node.subtree_id = sid  # for rendering
        return node

    def _resolve_ended_by(self) -> None:
        from .control import GuardedAction, Until

        guarded = [p for p, n in self.nodes.items() if isinstance(n, (Until, GuardedAction))]
        for node, path, spec in self._ended_by:
            want = node.value("action")
            matches = [p for p in guarded if p == want or p.endswith("/" + want)]
            if len(matches) > 1 and want not in matches:
                # a name found in several places (a subtree called more than once): the one
                # nearest the EndedBy, i.e. sharing the longest path with it, if only one does
                matches = _nearest(matches, path)
            if len(matches) != 1:
                what = "no" if not matches else f"{len(matches)} ({', '.join(matches)})"
                raise TreeError(f"action '{want}' matches {what} until/guarded nodes"
                                f"{did_you_mean(want, [p.rsplit('/', 1)[-1] for p in guarded])}",
                                spec.file, spec.param_lines.get("action", spec.line), path, spec.type, "action")
            node.resolved_path = matches[0]


def _nearest(paths: list[str], path: str) -> list[str]:
    """Those of ``paths`` that share the most leading path segments with ``path``."""
    shared = {p: len(os.path.commonprefix([p.split("/"), path.split("/")])) for p in paths}
    best = max(shared.values())
    return [p for p in paths if shared[p] == best]


# ---------------------------------------------------------------------------------------
# Entry points


def parse_overrides(items: list[str]) -> tuple[dict[str, dict[str, Any]], dict[str, Any]]:
    """``--set path/to/node.port=value`` and ``--set key=value`` (a blackboard entry).
    Values are read as YAML (numbers, lists, strings)."""
    nodes: dict[str, dict[str, Any]] = {}
    keys: dict[str, Any] = {}
    for item in items:
        if "=" not in item:
            raise TreeError(f"--set expects PORT=VALUE, got '{item}'")
        lhs, rhs = item.split("=", 1)
        lhs = lhs.strip()
        if not lhs or lhs.endswith((".", "/")) or lhs.startswith(".") or len(lhs) > 500 or len(rhs) > 10_000:
            raise TreeError(f"--set expects PORT=VALUE (path/to/node.port=VALUE or key=VALUE), got '{item[:80]}'")
        try:
            value = yaml.safe_load(rhs)
        except yaml.YAMLError:
            value = rhs
        except (ValueError, OverflowError, RecursionError) as exc:
            raise TreeError(f"--set {lhs}: cannot read the value: {exc}") from None
        if "." in lhs.rsplit("/", 1)[-1]:
            path, port = lhs.rsplit(".", 1)
            nodes.setdefault(path, {})[port] = value
        else:
            keys[lhs.lstrip("/")] = value
    return nodes, keys


def load_tree(path: Path | str, overrides: Optional[dict[str, dict[str, Any]]] = None) -> BuiltTree:
    """Read, check and build a tree file (YAML or XML). Raises TreeError."""
    library = load_library(Path(path))
    Checker(library).check_all()
    return Builder(library, overrides).build()


def seed_blackboard(tree: BuiltTree, values: dict[str, Any], source: str) -> None:
    """Write the values the tree reads (from a cell file or --set) to the blackboard, typed by
    the ports that read them."""
    client = py_trees.blackboard.Client(name="seed")
    for key, (port, where) in tree.reads.items():
        name = key.lstrip("/")
        if name not in values:
            continue
        value = values[name]
        try:
            typed = value if isinstance(value, (Pose,)) or port.data_type is object else convert(value, port)
        except PortValueError as exc:
            raise TreeError(f"entry '{name}' (read by {where}) {exc}", source) from None
        client.register_key(key, access=py_trees.common.Access.WRITE)
        client.set(key, typed)


def missing_inputs(tree: BuiltTree, values: dict[str, Any]) -> list[str]:
    """Entries some node reads that no node writes and ``values`` does not provide."""
    return [f"{{{k.lstrip('/')}}} read by {where}" for k, (port, where) in tree.reads.items()
            if k not in tree.writes and k.lstrip("/") not in values]


def _clients_of(node: Any) -> list:
    """The blackboard clients a node holds (py_trees' ``blackboards`` and any attribute that
    is one, or holds one one level down)."""
    Client = py_trees.blackboard.Client
    found = list(getattr(node, "blackboards", []) or [])
    for value in list(vars(node).values()):
        if isinstance(value, Client):
            found.append(value)
        elif hasattr(value, "__dict__") and not isinstance(value, (type, py_trees.behaviour.Behaviour)):
            found.extend(v for v in vars(value).values() if isinstance(v, Client))
    unique = {id(c): c for c in found}
    return list(unique.values())


def release(tree: BuiltTree) -> None:
    """Unregister every blackboard client of a tree that will not run (``validate``, ``render``,
    ``export``): py_trees keeps each client in a global registry otherwise, so building many
    trees in one process would grow without bound."""
    for node in tree.root.iterate():
        for client in _clients_of(node):
            try:
                client.unregister(clear=False)
            except KeyError:  # already unregistered
                pass

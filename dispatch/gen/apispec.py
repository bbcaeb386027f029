"""The API description: every GL and GLX command Tessera knows, read from the Khronos registry
(gl.xml, glx.xml) and the hand-written overlay (dispatch/spec/overlay.toml).

Every generator imports this module and nothing else reads the registry, so the dispatch table,
the faker's entry points, the SPUs and (later) the packer and unpacker all agree on one list.
Standard library only: it runs from CMake on a bare Debian machine.
"""

import re
import tomllib
import xml.etree.ElementTree as ET
from dataclasses import dataclass, field

@dataclass
class Param:
    name: str
    ctype: str  # C type, e.g. "const GLfloat *"
    base: str  # the named type without qualifiers or stars, e.g. "GLfloat"
    len: str | None = None  # registry len expression: "3", "count", "COMPSIZE(pname)", ...
    group: str | None = None  # registry enum group

    @property
    def is_pointer(self) -> bool:
        return "*" in self.ctype

    @property
    def is_const_pointer(self) -> bool:
        """True when the callee only reads through this pointer ("const T *", "const T *const *")."""
        return self.is_pointer and self.ctype.startswith("const") and "**" not in self.ctype


@dataclass
class Command:
    name: str
    ret: str  # C return type, "void" for none
    params: list[Param]
    api: str  # "gl", "glx", or "cr" (Tessera's window-system commands: never exported)
    categories: list[str] = field(default_factory=list)  # features and extensions adding it
    alias: str | None = None  # registry alias (same behaviour as another command)
    opcode: int = 0  # stable number from dispatch/spec/opcodes.txt
    sync: bool = False  # must wait for the far side (returns a value or writes output)
    faker_role: str | None = None  # "own", "create_context", "destroy_context", "make_current"
    ret_group: str | None = None  # registry enum group of the return value

    @property
    def returns(self) -> bool:
        return self.ret.strip() != "void"

    @property
    def is_glx(self) -> bool:
        return self.api == "glx"

    @property
    def is_cr(self) -> bool:
        return self.api == "cr"

    def c_params(self) -> str:
        if not self.params:
            return "void"
        return ", ".join(_decl(p.ctype, p.name) for p in self.params)

    def c_param_types(self) -> list[str]:
        return [p.ctype for p in self.params]

    def call_args(self) -> str:
        return ", ".join(p.name for p in self.params)

    def first_version(self) -> str | None:
        """The first GL/GLX version feature that requires this command, if any."""
        for c in self.categories:
            if "_VERSION_" in c:
                return c
        return None


def _decl(ctype: str, name: str) -> str:
    ctype = ctype.strip()
    if ctype.endswith("*"):
        return f"{ctype}{name}"
    return f"{ctype} {name}"


def _norm_type(text: str) -> str:
    t = " ".join(text.split())
    t = t.replace(" *", "*").replace("*", " *").replace("* *", "**").replace("* const", "*const")
    t = re.sub(r"\s+", " ", t).strip()
    # Canonical spelling: "const T *", "const T *const *", "T **".
    t = t.replace("**", "* *").replace("* *", "**")
    return t.replace(" *const*", " *const *")


def _parse_param_xml(p: ET.Element) -> Param:
    name = p.find("name").text
    text = "".join(p.itertext())
    ctype = text[: text.rfind(name)]
    ptype = p.find("ptype")
    base = ptype.text if ptype is not None else ctype.replace("const", "").replace("*", "").strip()
    return Param(name=name, ctype=_norm_type(ctype), base=base, len=p.get("len"), group=p.get("group"))


def _parse_param_decl(decl: str, lens: dict) -> Param:
    m = re.match(r"^(.*?)(\w+)\s*$", decl.strip())
    if not m:
        raise ValueError(f"overlay: cannot parse parameter '{decl}'")
    ctype, name = m.group(1), m.group(2)
    base = ctype.replace("const", "").replace("*", "").strip()
    return Param(name=name, ctype=_norm_type(ctype), base=base, len=lens.get(name))


def _proto(c: ET.Element) -> tuple[str, str]:
    proto = c.find("proto")
    name = proto.find("name").text
    text = "".join(proto.itertext())
    ret = _norm_type(text[: text.rfind(name)]) or "void"
    return name, ret


class Api:
    """All commands, in opcode order (which is also dispatch-slot order)."""

    def __init__(self, gl_xml: str, glx_xml: str, overlay_path: str, opcodes_path: str,
                 strict: bool = True):
        """strict=False loads commands that have no opcode yet (for opcodes.py --append)."""
        with open(overlay_path, "rb") as f:
            self.overlay = tomllib.load(f)
        skip = set(self.overlay.get("registry", {}).get("skip", []))
        by_name: dict[str, Command] = {}
        self.enums: dict[int, list[str]] = {}
        self.enum_values: dict[str, int] = {}
        self.gl_types: list[str] = []
        self.glx_types: list[str] = []

        for api, path in (("gl", gl_xml), ("glx", glx_xml)):
            root = ET.parse(path).getroot()
            for c in root.find("commands"):
                name, ret = _proto(c)
                if name in skip:
                    continue
                params = [_parse_param_xml(p) for p in c.findall("param")]
                alias = c.find("alias")
                by_name[name] = Command(name, ret, params, api,
                                        alias=alias.get("name") if alias is not None else None,
                                        ret_group=c.find("proto").get("group"))
            for feat in root.findall("feature"):
                if feat.get("api") not in ("gl", "glx"):
                    continue
                for cmd in feat.findall("require/command"):
                    n = cmd.get("name")
                    if n in by_name:
                        by_name[n].categories.append(feat.get("name"))
            for ext in root.find("extensions"):
                for req in ext.findall("require"):
                    for cmd in req.findall("command"):
                        n = cmd.get("name")
                        if n in by_name and ext.get("name") not in by_name[n].categories:
                            by_name[n].categories.append(ext.get("name"))
            for enums in root.findall("enums"):
                for e in enums.findall("enum"):
                    if e.get("api") not in (None, "gl") or api != "gl":
                        continue
                    try:
                        v = int(e.get("value"), 0)
                    except (TypeError, ValueError):
                        continue
                    self.enum_values[e.get("name")] = v
                    if e.get("group") == "SpecialNumbers" and e.get("name") not in ("GL_FALSE", "GL_TRUE", "GL_ZERO", "GL_ONE", "GL_NONE"):
                        continue
                    self.enums.setdefault(v, []).append(e.get("name"))
            self._collect_types(root, api)

        for extra in self.overlay.get("command", []):
            lens = extra.get("lens", {})
            params = [_parse_param_decl(d, lens) for d in extra.get("params", [])]
            n = extra["name"]
            api = "glx" if n.startswith("glX") else "cr" if n.startswith("cr") else "gl"
            by_name[extra["name"]] = Command(extra["name"], _norm_type(extra.get("return", "void")),
                                             params, api, categories=[extra["category"]])

        faker = self.overlay.get("faker", {})
        for role in ("own", "create_context", "destroy_context", "make_current"):
            for n in faker.get(role, []):
                by_name[n].faker_role = role

        sync_cfg = self.overlay.get("sync", {})
        for c in by_name.values():
            c.sync = c.returns or any(p.is_pointer and not p.is_const_pointer for p in c.params)
        for n in sync_cfg.get("force_sync", []):
            by_name[n].sync = True
        for n in sync_cfg.get("force_async", []):
            by_name[n].sync = False

        self.opcodes = read_opcodes(opcodes_path)
        missing = sorted(set(by_name) - set(self.opcodes))
        self.missing_opcodes = missing
        if missing and strict:
            raise SystemExit(
                f"{opcodes_path}: {len(missing)} commands have no opcode (first: {missing[0]}); "
                f"run: python3 dispatch/gen/opcodes.py --append  (opcodes are append-only)")
        gone = sorted(set(self.opcodes) - set(by_name))
        self.retired = gone  # opcodes stay reserved even if a command leaves the description
        for n, c in by_name.items():
            c.opcode = self.opcodes.get(n, 1 << 30)
        self.commands = sorted(by_name.values(), key=lambda c: c.opcode)
        self.by_name = by_name
        self.unsupported_exports = list(self.overlay.get("glvnd", {}).get("unsupported_exports", []))
        self.mesa22_extensions = list(self.overlay.get("mesa22", {}).get("extensions", []))
        self.get_counts = dict(self.overlay.get("get_counts", {}))

    def _collect_types(self, root: ET.Element, api: str) -> None:
        for t in root.find("types"):
            text = "".join(t.itertext()).strip()
            if not text or text.startswith("#include"):
                continue
            if api == "gl":
                self.gl_types.append(text)
            elif "Event" not in text:
                # The GLX event structs stay out: no command takes them, and they would clash
                # with <GL/glx.h> in code that includes both.
                self.glx_types.append(text)

    def slot_count(self) -> int:
        return len(self.commands)


def read_opcodes(path: str) -> dict[str, int]:
    """opcodes.txt: '<number> <name>' per line, numbers strictly increasing from 1."""
    ops: dict[str, int] = {}
    last = 0
    with open(path) as f:
        for lineno, line in enumerate(f, 1):
            line = line.split("#", 1)[0].strip()
            if not line:
                continue
            num, name = line.split()
            n = int(num)
            if n != last + 1:
                raise SystemExit(f"{path}:{lineno}: opcode {n} after {last}: numbers must run 1, 2, 3, ...")
            if name in ops:
                raise SystemExit(f"{path}:{lineno}: {name} has two opcodes")
            ops[name] = n
            last = n
    return ops

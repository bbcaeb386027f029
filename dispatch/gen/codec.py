"""The encoding plan of every command (docs/wire-format.md), and the generated packer,
unpacker and pack-SPU functions that follow from it.

One plan serves both sides, as in Chrome's GPU command buffer: the encoder and the validating
decoder come from the same description, so they cannot disagree about a layout.

A command is
  generic      every operand's size follows from the API description: generated here;
  special      named in the overlay's [codec] special list: hand-written in packer/ and
               unpacker/ (pixel transfer, client arrays, strings returned by pointer, ...);
  unpackable   neither: the pack SPU refuses it by name (the reason is in the plan).
"""

import re
from dataclasses import dataclass

import apispec

# Bytes of one element of each base type on the wire and in memory (LP64).
ELEM_SIZE = {
    "GLenum": 4, "GLuint": 4, "GLint": 4, "GLsizei": 4, "GLfloat": 4, "GLdouble": 8, "void": 1,
    "GLfixed": 4, "GLshort": 2, "GLboolean": 1, "GLuint64": 8, "GLchar": 1, "GLubyte": 1,
    "GLintptr": 8, "GLbyte": 1, "GLhalfNV": 2, "GLuint64EXT": 8, "GLbitfield": 4,
    "GLsizeiptr": 8, "GLint64EXT": 8, "GLint64": 8, "GLushort": 2, "GLhandleARB": 4,
    "GLclampf": 4, "GLcharARB": 1, "GLintptrARB": 8, "GLsizeiptrARB": 8, "GLclampd": 8,
    "GLclampx": 4,
}
# Scalar parameter types that can travel by value.
SCALARS = set(ELEM_SIZE) - {"void"}

_LEN_RE = re.compile(r"^\s*([A-Za-z_]\w*|\d+)\s*(?:([*/])\s*(\d+))?\s*$")


@dataclass
class Operand:
    kind: str  # "scalar", "array" (input), "string" (input, NUL-terminated), "out"
    param: apispec.Param
    elem: int = 0  # element size in bytes (arrays, outputs)
    count: str = ""  # C++ expression for the element count, over parameter names


@dataclass
class Plan:
    command: apispec.Command
    status: str  # "generic", "special", "unpackable"
    reason: str = ""
    scalars: list | None = None
    arrays: list | None = None  # input arrays and strings, in parameter order
    outputs: list | None = None


def _count_expr(p: apispec.Param, names: dict) -> str | None:
    """A C++ element count for p's registry len, or None if it cannot be derived."""
    if p.len is None:
        return None
    if p.len.startswith("COMPSIZE(") and p.len.endswith(")"):
        args = [a.strip() for a in p.len[len("COMPSIZE("):-1].split(",") if a.strip()]
        # A single enum argument is a parameter name such as pname: its value count is known.
        if len(args) == 1 and args[0] in names and names[args[0]].ctype == "GLenum":
            return f"tessera::get_value_count({args[0]})"
        return None
    m = _LEN_RE.match(p.len)
    if not m:
        return None
    base, op, k = m.groups()
    if not base.isdigit() and (base not in names or names[base].is_pointer):
        return None
    term = base if base.isdigit() else f"tessera::codec::elems({base})"
    if op:
        return f"({term} {op} {k})"
    return term


def plan_command(c: apispec.Command, special: set[str], lens: dict | None = None) -> Plan:
    if c.name in special:
        return Plan(c, "special")
    if c.is_glx:
        return Plan(c, "unpackable", "GLX commands become cr* window-system commands")
    if c.returns and c.ret not in SCALARS:
        return Plan(c, "unpackable", f"returns {c.ret}, which cannot cross the wire")
    names = {p.name: p for p in c.params}
    scalars, arrays, outputs = [], [], []
    for p in c.params:
        if not p.is_pointer:
            if p.ctype.replace("const ", "") not in SCALARS:
                return Plan(c, "unpackable", f"parameter {p.name} has type {p.ctype}")
            scalars.append(Operand("scalar", p))
            continue
        if p.ctype.count("*") != 1:
            return Plan(c, "unpackable", f"parameter {p.name} is a pointer to pointers")
        if p.base not in ELEM_SIZE:
            return Plan(c, "unpackable", f"parameter {p.name} points to {p.base}")
        override = (lens or {}).get(f"{c.name}.{p.name}")
        if override:
            # The overlay gives the element count as C++ over the other parameters.
            (arrays if p.is_const_pointer else outputs).append(
                Operand("array" if p.is_const_pointer else "out", p, ELEM_SIZE[p.base], f"({override})"))
            continue
        if p.is_const_pointer:
            # A name with no length (glGetUniformBlockIndex says COMPSIZE()) is NUL-terminated.
            if p.base in ("GLchar", "GLcharARB") and p.len in (None, f"COMPSIZE({p.name})",
                                                              "COMPSIZE()"):
                arrays.append(Operand("string", p, 1))
                continue
            count = _count_expr(p, names)
            if count is None:
                return Plan(c, "unpackable", f"the size of {p.name} ({p.len}) is not known")
            if p.base == "void" and not re.search(r"(size|Size|bytes|length|len)$", p.len or ""):
                # A void array counted in elements of a type another operand names (indices
                # by "count"): its bytes are not known from the description alone.
                return Plan(c, "unpackable", f"the byte size of {p.name} ({p.len} elements) is not known")
            arrays.append(Operand("array", p, ELEM_SIZE[p.base], count))
        else:
            count = _count_expr(p, names)
            if count is None:
                return Plan(c, "unpackable", f"the size of output {p.name} ({p.len}) is not known")
            outputs.append(Operand("out", p, ELEM_SIZE[p.base], count))
    return Plan(c, "generic", scalars=scalars, arrays=arrays, outputs=outputs)


def plans(api: apispec.Api) -> list[Plan]:
    cfg = api.overlay.get("codec", {})
    special = set(cfg.get("special", []))
    return [plan_command(c, special, cfg.get("lens", {})) for c in api.commands]


HEADER = "// Generated by dispatch/gen/codec.py from the API description. Do not edit.\n"


def _args(c: apispec.Command, unnamed: tuple = ()) -> str:
    """", T a, U b": the parameters; those in `unnamed` (outputs the encoder never reads) keep
    their name only in a comment."""
    return "".join(", " + (apispec._decl(p.ctype, p.name) if p.name not in unnamed
                           else f"{p.ctype} /*{p.name}*/") for p in c.params)


def _outputs(pl: "Plan") -> tuple:
    return tuple(o.param.name for o in (pl.outputs or []))


def _cell(p: apispec.Param) -> str:
    return p.ctype.replace("const ", "").strip()


def _encoder_bodies(ps: list[Plan]) -> list[str]:
    out = []
    for pl in ps:
        if pl.status != "generic":
            continue
        c = pl.command
        sync = c.sync
        out.append(f"inline void pack_{c.name}(Packer& pk_{', std::uint64_t request_id_' if sync else ''}{_args(c, _outputs(pl))}) {{")
        sizes = []
        for a in pl.arrays:
            if a.kind == "string":
                out.append(f"  const std::uint64_t n_{a.param.name} = codec::string_bytes({a.param.name});")
            else:
                out.append(f"  const std::uint64_t n_{a.param.name} = {a.param.name} ? codec::byte_count({a.count}, {a.elem}) : 0;")
            sizes.append(f"codec::array_cell(n_{a.param.name})")
        fixed = 8 + (8 if sync else 0) + 8 * len(pl.scalars)
        size = " + ".join([str(fixed)] + sizes)
        out.append(f"  pk_.begin({c.opcode}, {size});")
        if sync:
            out.append("  pk_.put<std::uint64_t>(request_id_);")
        for s_ in pl.scalars:
            out.append(f"  pk_.put<{_cell(s_.param)}>({s_.param.name});")
        for a in pl.arrays:
            out.append(f"  pk_.array({a.param.name}, n_{a.param.name});")
        out.append("  pk_.end();")
        out.append("}\n")
    return out


def gen_packer(api: apispec.Api, ps: list[Plan]) -> str:
    # The encoders are inline in generated.h, so each caller gets the fast path without a
    # call; this file only checks that the header compiles on its own.
    return "\n".join([HEADER, '#include "tessera/packer/generated.h"', ""])


def gen_packer_header(api: apispec.Api, ps: list[Plan]) -> str:
    out = [HEADER, "#pragma once\n",
           "// Encoders for every generic command: scalars first, then arrays (docs/wire-format.md).",
           "// Inline: a call through the pack SPU is then a bounds check and a few stores.\n",
           '#include "tessera/dispatch/get_counts.h"', '#include "tessera/packer/packer.h"\n',
           "namespace tessera::packer {\n"]
    out += _encoder_bodies(ps)
    out.append("}  // namespace tessera::packer\n")
    return "\n".join(out)


def gen_unpacker(api: apispec.Api, ps: list[Plan]) -> str:
    out = [HEADER, "// Validating decoders for every generic command. Every length is checked against the",
           "// message before anything is read; a failure names the command and what was wrong.\n",
           '#include "tessera/unpacker/unpacker.h"', '#include "tessera/dispatch/get_counts.h"\n',
           "namespace tessera::unpacker {", "namespace {\n"]
    for i, pl in enumerate(ps):
        if pl.status != "generic":
            continue
        c = pl.command
        out.append(f"bool d_{c.name}([[maybe_unused]] Reader& r_, const DispatchTable& t_,"
                   f" [[maybe_unused]] ReplySink& reply_) {{")
        if c.sync:
            out.append("  std::uint64_t request_id_ = 0;")
            out.append("  if (!r_.get(request_id_)) return false;")
        for s in pl.scalars:
            out.append(f"  {_cell(s.param)} {s.param.name}{{}};")
            out.append(f"  if (!r_.get({s.param.name})) return false;")
        for a in pl.arrays:
            t = a.param.ctype
            if a.kind == "string":
                out.append(f"  {t}{a.param.name} = nullptr;")
                out.append(f"  if (!r_.string({a.param.name}, \"{a.param.name}\")) return false;")
            else:
                out.append(f"  {t}{a.param.name} = nullptr;")
                out.append(f"  if (!r_.array({a.param.name}, codec::byte_count({a.count}, {a.elem}), \"{a.param.name}\")) return false;")
        for o in pl.outputs:
            base = o.param.ctype.replace("*", "").strip()
            out.append(f"  Output<{base}> {o.param.name}(r_, codec::byte_count({o.count}, {o.elem}), \"{o.param.name}\");")
            out.append(f"  if (!{o.param.name}.ok()) return false;")
        if pl.outputs:
            # Past the client's memory cap: GL_OUT_OF_MEMORY, the query not made.
            refused = " || ".join(f"{o.param.name}.refused()" for o in pl.outputs)
            out.append(f"  if ({refused}) {{")
            if c.sync:
                out.append("    ReplyWriter w_(reply_, request_id_);")
                if c.returns:
                    out.append(f"    w_.result(static_cast<{c.ret}>(0));")
                for o in pl.outputs:
                    out.append("    w_.no_output();")
                out.append("    w_.send();")
            out.append("    return true;")
            out.append("  }")
        call_args = ", ".join(p.name if not any(o.param is p for o in pl.outputs) else f"{p.name}.data()"
                              for p in c.params)
        if pl.outputs:
            # GL leaves a query's outputs alone when the query raises an error (ErrorWatch).
            out.append("  ErrorWatch watch_(r_, t_);")
        if c.returns:
            out.append(f"  const {c.ret} result_ = t_.{c.name}({call_args});")
        else:
            out.append(f"  t_.{c.name}({call_args});")
        if pl.outputs:
            out.append("  const bool failed_ = watch_.failed();")
        if c.sync:
            out.append("  ReplyWriter w_(reply_, request_id_);")
            if c.returns:
                out.append("  w_.result(result_);")
            for o in pl.outputs:
                out.append(f"  if (failed_) w_.no_output(); else w_.output({o.param.name});")
            out.append("  w_.send();")
        out.append("  return true;")
        out.append("}\n")
    out.append("}  // namespace\n")
    out.append("const DecodeFn kGeneratedDecoders[kCommandCount] = {")
    for pl in ps:
        out.append(f"    &d_{pl.command.name}," if pl.status == "generic" else "    nullptr,")
    out.append("};\n")
    out.append("const char* const kUndecodableReasons[kCommandCount] = {")
    for pl in ps:
        r = pl.reason if pl.status == "unpackable" else ("hand-written" if pl.status == "special" else "")
        out.append(f'    "{r}",')
    out.append("};\n")
    out.append("}  // namespace tessera::unpacker\n")
    return "\n".join(out)


def gen_pack_functions(api: apispec.Api, ps: list[Plan]) -> str:
    """The pack SPU's slot functions: encode, and for sync commands wait for the reply."""
    out = [HEADER, '#include "pack_functions.h"', '#include "tessera/dispatch/get_counts.h"',
           '#include "tessera/packer/generated.h"\n',
           "namespace tessera::pack {", "namespace {\n"]
    for pl in ps:
        if pl.status != "generic":
            continue
        c = pl.command
        args = c.call_args()
        out.append(f"{c.ret} s_{c.name}(void* self_{_args(c)}) {{")
        out.append("  PackTarget& pt_ = *static_cast<PackTarget*>(self_);")
        if not c.sync:
            out.append(f"  packer::pack_{c.name}(*pt_.packer_{', ' if args else ''}{args});")
        else:
            out.append("  const std::uint64_t id_ = pt_.next_request_id();")
            out.append(f"  packer::pack_{c.name}(*pt_.packer_, id_{', ' if args else ''}{args});")
            out.append(f"  ReplyReader rr_ = pt_.round_trip(id_, \"{c.name}\");")
            if c.returns:
                out.append(f"  {c.ret} result_{{}};")
                out.append("  rr_.result(result_);")
            for o in pl.outputs:
                out.append(f"  rr_.output({o.param.name}, codec::byte_count({o.count}, {o.elem}));")
            if c.returns:
                out.append("  return result_;")
            elif not pl.outputs:
                out.append("  (void)rr_;  // nothing to read: the round trip is the point")
        out.append("}\n")
    out.append("}  // namespace\n")
    out.append("void install_generated(DispatchTable& table, PackTarget* target) {")
    out.append("  RawSlot* slots = raw_slots(table);")
    for i, pl in enumerate(ps):
        if pl.status == "generic":
            out.append(f"  slots[{i}] = {{reinterpret_cast<RawFn>(&s_{pl.command.name}), target}};")
    out.append("}\n")
    out.append("}  // namespace tessera::pack\n")
    return "\n".join(out)


def _test_value(p: apispec.Param, i: int) -> str:
    t = p.ctype.replace("const ", "").strip()
    if t in ("GLfloat", "GLclampf"):
        return f"{i}.5f"
    if t in ("GLdouble", "GLclampd"):
        return f"{i}.25"
    if t == "GLboolean":
        return "1"
    if ELEM_SIZE.get(t) == 8:
        return f"static_cast<{t}>((1ll << 40) + {i})"
    if t in ("GLshort", "GLbyte"):
        return f"static_cast<{t}>(-{i})"
    return f"static_cast<{t}>({i + 1})"


def gen_roundtrip_test(api: apispec.Api, ps: list[Plan]) -> str:
    """Encode every generic async command, decode it into a table that encodes again, and
    compare the bytes: every scalar and array must survive the trip unchanged."""
    out = [HEADER, "#include <string>", "#include <vector>\n",
           '#include "codec_test_support.h"', '#include "tessera/dispatch/get_counts.h"',
           '#include "tessera/packer/generated.h"\n',
           "namespace tessera::codec_test {", "namespace {\n"]
    cases = [pl for pl in ps if pl.status == "generic" and not pl.command.sync]
    for pl in cases:
        c = pl.command
        out.append(f"void r_{c.name}(void* self_{_args(c)}) {{")
        out.append(f"  packer::pack_{c.name}(*static_cast<packer::Packer*>(self_){', ' if c.params else ''}{c.call_args()});")
        out.append("}")
    out.append("\n}  // namespace\n")
    out.append("void install_repack(DispatchTable& t, packer::Packer* pk) {")
    out.append("  RawSlot* s = raw_slots(t);")
    for pl in cases:
        out.append(f"  s[slot::{pl.command.name}] = {{reinterpret_cast<RawFn>(&r_{pl.command.name}), pk}};")
    out.append("}\n")
    out.append("int run_all(RoundTrip& rt_) {")
    out.append("  int count_ = 0;")
    for pl in cases:
        c = pl.command
        counted = {a.count for a in pl.arrays}
        out.append("  {")
        for i, p in enumerate(c.params):
            if p.is_pointer:
                continue
            cell = p.ctype.replace("const ", "").strip()
            val = "3" if any(re.search(rf"\b{p.name}\b", x) for x in counted) and ELEM_SIZE.get(cell, 4) == 4 \
                and cell not in ("GLfloat", "GLclampf", "GLenum") else _test_value(p, i)
            out.append(f"    {cell} {p.name} = {val};")
        for a in pl.arrays:
            if a.kind == "string":
                out.append(f'    const char {a.param.name}_s[] = "{a.param.name}_value";')
                out.append(f"    {a.param.ctype}{a.param.name} = {a.param.name}_s;")
            else:
                out.append(f"    std::vector<unsigned char> {a.param.name}_b = pattern(codec::byte_count({a.count}, {a.elem}));")
                out.append(f"    {a.param.ctype}{a.param.name} = reinterpret_cast<{a.param.ctype}>({a.param.name}_b.data());")
        args = c.call_args()
        out.append(f"    packer::pack_{c.name}(rt_.first(){', ' if args else ''}{args});")
        out.append(f'    rt_.check("{c.name}");')
        out.append("    ++count_;")
        out.append("  }")
    out.append("  return count_;")
    out.append("}\n")
    out.append(f"const int kRoundTripCases = {len(cases)};\n")
    out.append("}  // namespace tessera::codec_test\n")
    return "\n".join(out)

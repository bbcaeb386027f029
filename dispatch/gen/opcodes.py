"""Keeps dispatch/spec/opcodes.txt, the committed table of stable opcodes.

The table is append-only: a command keeps its number for ever, so recorded streams stay
readable. `--append` gives numbers to commands the API description has and the table lacks;
`--check` (the default) fails if any are missing. Run from the source root:
    python3 dispatch/gen/opcodes.py --append
"""

import argparse
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import apispec  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
SPEC = os.path.join(HERE, "..", "spec")


def _order(api: "apispec.Api", names: set[str]) -> list[str]:
    """Deterministic order for new numbers: GL versions, GL extensions, Tessera's own, GLX."""
    cmds = [api.by_name[n] for n in names]

    def key(c):
        v = c.first_version()
        if c.is_glx:
            group = 3
        elif c.is_cr:
            group = 4
        elif v:
            group = 0
        elif any(cat.startswith("GL_CR_") for cat in c.categories):
            group = 2
        else:
            group = 1
        ver = tuple(int(x) for x in v.split("_")[-2:]) if v else (99, 99)
        return (group, ver, c.name)

    return [c.name for c in sorted(cmds, key=key)]


def main() -> int:
    ap = argparse.ArgumentParser()
    ap.add_argument("--append", action="store_true")
    ap.add_argument("--gl-xml", default="/usr/share/khronos-api/gl.xml")
    ap.add_argument("--glx-xml", default="/usr/share/khronos-api/glx.xml")
    a = ap.parse_args()
    path = os.path.join(SPEC, "opcodes.txt")
    if not os.path.exists(path):
        with open(path, "w") as f:
            f.write("# Stable opcodes: '<number> <command>'. Append-only; never renumber or reuse.\n"
                    "# Written by dispatch/gen/opcodes.py --append.\n")
    existing = apispec.read_opcodes(path)
    api = apispec.Api(a.gl_xml, a.glx_xml, os.path.join(SPEC, "overlay.toml"), path, strict=False)
    if not api.missing_opcodes:
        print(f"{path}: every command has an opcode ({len(existing)} in the table)")
        return 0
    if not a.append:
        print(f"{path}: {len(api.missing_opcodes)} commands have no opcode; run with --append",
              file=sys.stderr)
        return 1
    new = _order(api, set(api.missing_opcodes))
    n = max(existing.values(), default=0)
    with open(path, "a") as f:
        for name in new:
            n += 1
            f.write(f"{n} {name}\n")
    print(f"{path}: appended {len(new)} opcodes, now {n}")
    return 0


if __name__ == "__main__":
    sys.exit(main())

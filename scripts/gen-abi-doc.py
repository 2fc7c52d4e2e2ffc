#!/usr/bin/env python3
"""Generates docs/abi-reference.md from the ABI headers in abi/vmfer.

The headers are the contract; this page is their comments laid out per
header: the header's rationale, its constants and, for every struct, each
member with its one-line contract. `--check` exits 1 when the page in the
tree differs from what the headers give (ctest runs it)."""
import pathlib
import re
import sys

ROOT = pathlib.Path(__file__).resolve().parent.parent
ABI = ROOT / "abi" / "vmfer"
OUT = ROOT / "docs" / "abi-reference.md"
ORDER = ["version.h", "status.h", "entry.h", "plugin.h", "params.h", "host.h",
         "stream.h", "env.h", "batch.h", "algorithm.h", "sampler.h",
         "ext/action-gradients.h", "ext/env-goal.h", "ext/env-render.h"]


def clean_comment(text):
    text = re.sub(r"^/\*+|\*+/$", "", text.strip())
    lines = [re.sub(r"^\s*\* ?", "", l) for l in text.splitlines()]
    return "\n".join(lines).strip()


def one_line(text):
    return " ".join(clean_comment(text).split())


def render(path):
    src = path.read_text()
    rel = path.relative_to(ABI.parent)
    out = [f"## `{rel}`", ""]
    top = re.match(r"\s*(/\*.*?\*/)", src, re.S)
    if top:
        body = clean_comment(top.group(1)).split("\n", 1)
        out += ["```text", body[1].strip() if len(body) > 1 else body[0], "```", ""]
    rows, comment, in_comment = [], [], False
    for line in src.splitlines():
        stripped = line.strip()
        if in_comment or stripped.startswith("/*"):
            comment = [] if not in_comment else comment
            comment.append(stripped)
            in_comment = not stripped.endswith("*/")
            continue
        d = re.match(r"#define (VMFER_[A-Z0-9_]+)\s+(.+)", stripped)
        if d and not d.group(1).endswith("_H") and not d.group(2).endswith("\\") \
                and d.group(1) not in [r[0] for r in rows]:
            rows.append((d.group(1), d.group(2).strip(), one_line("\n".join(comment))))
        elif stripped and not stripped.startswith(("#if", "#el")):
            comment = []
    if rows:
        out += ["| constant | value | meaning |", "|---|---|---|"]
        out += [f"| `{n}` | `{v}` | {d} |" for n, v, d in rows]
        out.append("")
    for m in re.finditer(r"((?:/\*(?:(?!\*/).)*\*/\s*)?)typedef struct (\w+) \{(.*?)\} (\w+);", src, re.S):
        comment, _, body, name = m.groups()
        out += [f"### `{name}`", ""]
        if comment.strip():
            out += [one_line(comment), ""]
        out += ["| member | contract |", "|---|---|"]
        for mm in re.finditer(r"((?:/\*(?:(?!\*/).)*\*/\s*)+)([^;/]+);", body, re.S):
            doc, decl = mm.groups()
            decl = " ".join(decl.split())
            fn = re.search(r"\(\*(\w+)\)", decl)
            member = fn.group(1) + "()" if fn else decl.split()[-1].lstrip("*")
            out.append(f"| `{member}` | {one_line(doc)} <br>`{decl}` |")
        out.append("")
    return out


def generate():
    lines = ["# ABI reference (v1)", "",
             "Generated from the headers in `abi/vmfer/` by `scripts/gen-abi-doc.py`;",
             "the headers are the contract and this page is their comments, laid out.",
             "A test fails when the two disagree. Thread tags: `[control thread]`,",
             "`[learner thread]`, `[thread-safe]`; `(required)` members must not be NULL.",
             ""]
    for name in ORDER:
        lines += render(ABI / name)
    return "\n".join(lines).rstrip() + "\n"


if __name__ == "__main__":
    text = generate()
    if "--check" in sys.argv:
        if not OUT.exists() or OUT.read_text() != text:
            print(f"{OUT} is out of date: run scripts/gen-abi-doc.py", file=sys.stderr)
            sys.exit(1)
        print("abi-reference.md is up to date")
    else:
        OUT.write_text(text)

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
ORDER = ["conventions.h", "version.h", "status.h", "entry.h", "plugin.h", "params.h", "host.h",
         "stream.h", "env.h", "batch.h", "algorithm.h", "feedback.h",
         "sampler.h", "feedback/td-error.h", "feedback/action-gradients.h",
         "feedback/actor-weights.h", "feedback/actor-actions.h",
         "ext/algorithm-feedback.h", "ext/algorithm-critic-values.h",
         "ext/sampler-refresh.h", "ext/env-goal.h", "ext/env-render.h"]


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
        # The first paragraph is the title ("vmfer/x.h -- what it is"), however
        # many lines it takes; the rest is the header's rationale.
        parts = re.split(r"\n\s*\n", clean_comment(top.group(1)), maxsplit=1)
        title = " ".join(parts[0].split())
        title = re.sub(r"^\S+\.h -- ", "", title)
        out += [title[:1].upper() + title[1:], ""]
        if len(parts) > 1:
            out += ["```text", parts[1].strip(), "```", ""]
    rows, comment, in_comment = [], [], False
    condition = None  # the #if / #elif / #else branch a #define is in
    for line in src.splitlines():
        stripped = line.strip()
        if in_comment or stripped.startswith("/*"):
            comment = [] if not in_comment else comment
            comment.append(stripped)
            in_comment = not stripped.endswith("*/")
            continue
        c = re.match(r"#(if|elif|else|endif)\b\s*(.*)", stripped)
        if c:
            kind, cond = c.groups()
            if kind in ("if", "elif") and not cond.startswith("!defined(VMFER_"):
                condition = cond.strip()
            elif kind == "else" and condition is not None:
                condition = "otherwise"
            elif kind == "endif":
                condition = None
            continue
        d = re.match(r"#define (VMFER_[A-Z0-9_]+)(?:\s+(.*))?$", stripped)
        if d and not d.group(1).endswith("_H") and not (d.group(2) or "").endswith("\\"):
            name, value = d.group(1), (d.group(2) or "").strip()
            shown = f"`{value}`" if value else "(empty)"
            if condition:
                shown += f" ({condition})"
            known = [r for r in rows if r[0] == name]
            if known:
                known[0][1].append(shown)
            else:
                rows.append((name, [shown], one_line("\n".join(comment))))
        elif stripped:
            comment = []
    if rows:
        out += ["| constant | value | meaning |", "|---|---|---|"]
        out += [f"| `{n}` | {'; '.join(v)} | {d} |" for n, v, d in rows]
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
             "A test fails when the two disagree. `vmfer/conventions.h` (first below)",
             "defines the words of every contract: ownership, NULL, thread and state tags.",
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

#!/usr/bin/env python3
"""Writes tests/fixtures/thesis/numbers.toml: the chapter, section, figure, table and equation
numbers that exist in the thesis (Yuan 2016), read once from its plain text — numbers only,
none of its text. tests/reference_sources.rs checks every `source` of
studies/references/*.toml against the fixture (issue 25, Deliver 6).

Usage: scripts/thesis_numbers.py [THESIS.txt] > tests/fixtures/thesis/numbers.toml
(default THESIS.txt: ../shared/seed/000_b5166cf21812170d.txt beside the repository, or
../../shared/… beside a worktree).

What counts (the plain text's own layout):
- body: from the line "Chapter 1" after the table of contents to the line "Appendix";
  back matter: from "Appendix" on (appendix, bibliography, French résumé). The text numbers
  the back matter's figures, table and equations on in chapter 7 (fig. 7.17 is the appendix's
  first figure, table 7.1 the résumé's copy of table 4.1), so a citation of them would be
  ambiguous: they are listed apart and the test accepts the body only;
- a section: a body line "d.d Title" or "d.d.d Title";
- a chapter's "Conclusions": an unnumbered body line "Conclusions" inside the chapter;
- a figure / table: a caption line "Figure d.d:" / "Table d.d:";
- an equation: a display ending in "(d.d)$$".
"""

import hashlib
import os
import re
import sys


def version_key(s):
    return tuple(int(p) for p in s.split("."))


def main():
    repo = os.path.join(os.path.dirname(os.path.abspath(__file__)), "..")
    seed = os.path.join("shared", "seed", "000_b5166cf21812170d.txt")
    # ../shared beside the main checkout; ../../shared beside a worktree under wt/.
    found = [p for p in (os.path.join(repo, "..", seed), os.path.join(repo, "..", "..", seed))
             if os.path.exists(p)]
    path = sys.argv[1] if len(sys.argv) > 1 else found[0]
    raw = open(path, "rb").read()
    lines = raw.decode("utf-8").splitlines()
    # The contents list chapters as "1 Two-phase flow…", so the first line that is exactly
    # "Chapter 1" opens the body.
    start = next(i for i, l in enumerate(lines) if l.strip() == "Chapter 1")
    end = next(i for i, l in enumerate(lines) if i > start and l.strip() == "Appendix")
    parts = {"body": lines[start:end], "back_matter": lines[end:]}

    def numbers(part):
        out = {k: set() for k in ("chapters", "conclusions", "sections", "figures", "tables", "equations")}
        chapter = None
        for l in part:
            s = l.strip()
            m = re.fullmatch(r"Chapter (\d+)", s)
            if m:
                chapter = int(m.group(1))
                out["chapters"].add(chapter)
                continue
            if s == "Conclusions" and chapter is not None:
                out["conclusions"].add(chapter)
            m = re.match(r"(\d+\.\d+(?:\.\d+)?) [A-Za-z$]", s)
            if m:
                out["sections"].add(m.group(1))
            m = re.match(r"Figure (\d+\.\d+):", s)
            if m:
                out["figures"].add(m.group(1))
            m = re.match(r"Table (\d+\.\d+):", s)
            if m:
                out["tables"].add(m.group(1))
            for m in re.finditer(r"\((\d+\.\d+)\)\s*\$\$", s):
                out["equations"].add(m.group(1))
        return out

    print("# Chapter, section, figure, table and equation numbers of the thesis (Yuan 2016) — numbers")
    print("# only. Made by scripts/thesis_numbers.py (see its docstring for what counts) from the plain")
    print(f"# text {os.path.basename(path)} (sha256 {hashlib.sha256(raw).hexdigest()}).")
    print("# Do not edit by hand; tests/reference_sources.rs reads it.")
    for name, part in parts.items():
        n = numbers(part)
        if name != "body":
            print()
            print("# Appendix, bibliography and French résumé: numbered on in chapter 7 by the text;")
            print("# listed for completeness, not accepted as citations.")
            print(f"[{name}]")
        for key in ("chapters", "conclusions"):
            if name == "body":
                print(f"{key} = [{', '.join(str(c) for c in sorted(n[key]))}]")
        for key in ("sections", "figures", "tables", "equations"):
            vals = sorted(n[key], key=version_key)
            print(f"{key} = [{', '.join(chr(34) + v + chr(34) for v in vals)}]")


if __name__ == "__main__":
    main()

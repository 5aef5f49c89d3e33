#!/usr/bin/env python3
"""The printed equation numbers of the paper's LaTeX labels.

Usage: python3 docs/equation_numbers.py PAPER.tex

PAPER.tex is the LaTeX source of Pugnaloni, Madrid, Darias, "Forced silo discharge:
Simulation and theory" (arXiv:2509.04368, from arXiv's "TeX source"). The numbers are
counted as LaTeX numbers the equations: every equation and multline environment is one,
every line of an align, gather or eqnarray environment not marked \\notag or \\nonumber
is one, starred environments none. A label written on an unnumbered line names the next
numbered line of its environment (the number printed beside that equation). Prints one
line per label, "number label", in the order of the source; docs/theory.md's label map
carries these numbers.
"""
import re
import sys


def numbers(tex):
    tex = re.sub(r"(?<!\\)%.*", "", tex)  # comments
    out, n = [], 0
    for m in re.finditer(r"\\begin\{(equation|align|eqnarray|gather|multline)(\*?)\}(.*?)\\end\{\1\2\}", tex, re.S):
        if m.group(2) == "*":
            continue
        body = m.group(3)
        if m.group(1) in ("equation", "multline"):
            n += 1
            out += [(n, label) for label in re.findall(r"\\label\{([^}]*)\}", body)]
            continue
        pending = []
        for line in re.split(r"\\\\", body):
            pending += re.findall(r"\\label\{([^}]*)\}", line)
            if re.search(r"\\(notag|nonumber)\b", line):
                continue
            n += 1
            out += [(n, label) for label in pending]
            pending = []
        if pending:
            sys.exit(f"labels {pending} in an environment with no numbered line after them")
    return out


if __name__ == "__main__":
    if len(sys.argv) != 2:
        sys.exit(__doc__)
    for number, label in numbers(open(sys.argv[1], encoding="utf-8").read()):
        print(number, label)

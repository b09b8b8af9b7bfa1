#!/usr/bin/env python3
"""Mutations no one picks by hand, for tools/mutants/run.sh.

Reads the C++ sources of the layers asked for (src/core, src/chip, src/service by default),
finds every place where one of the usual mutation operators applies, and samples a few of them
in each function with a seeded random choice, so the same seed gives the same set. Prints the
rules in tools/mutants/mutations.txt's format; each is judged by the whole suites of its layer
(run.sh --rules FILE).

Operators (only outside string and character literals and comments):
  rel    a relational operator flipped or made inclusive: < <=, <= <, > >=, >= >, == !=, != ==
  arith  an arithmetic operator swapped: + -, - +, * /, / *
  logic  && ||, || &&
  const  a numeric constant changed by a factor (x2; 0 becomes 1)
  neg    an if's condition negated
  drop   a statement that assigns (a = b; a += b; ...) or a bare return; dropped

With --unseen, a line that a list already in tools/mutants/ mutates (mutations.txt, a
generated-*.txt, equivalent.txt) is not a candidate: the sample is of lines the tests were not
written against. With --unrun, only the very mutations those lists hold are left out: a line
mutated before may come again with another operator, so the sample is of mutations no run has
judged yet (the tests may have been written for a neighbour, never for one of these).

Usage: tools/mutants/generate.py [--seed N] [--per-function K] [--layers core,chip,service]
                                 [--sample N] [--unseen | --unrun]
"""
import argparse
import os
import random
import re
import sys

TOP = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

# The suites that judge a layer's mutations: its own tests and those of the layers above that
# exercise it through the real binary.
SUITES = {
    "core": "unit:*",
    "chip": "unit:*",
    "service": "unit:* dbus:*",
}

REL = {" < ": " <= ", " <= ": " < ", " > ": " >= ", " >= ": " > ", " == ": " != ", " != ": " == "}
ARITH = {" + ": " - ", " - ": " + ", " * ": " / ", " / ": " * "}
LOGIC = {" && ": " || ", " || ": " && "}
NUMBER = re.compile(r"(?<![\w.'])(\d+\.\d*(?:e[+-]?\d+)?|\d+(?:'\d+)*(?:e[+-]?\d+)?)(?![\w.'])")
ASSIGN = re.compile(r"^\s*[A-Za-z_][\w.\[\]>-]*(?:\(\))?\s*(?:=|\+=|-=|\*=|/=)\s[^=].*;\s*$")
FUNCTION = re.compile(r"^[A-Za-z].*\b([A-Za-z_]\w*(?:::\w+)*)\s*\(")


def code_mask(line):
    """A copy of the line with string/char literals and the comment blanked (same length)."""
    out, i, quote = [], 0, None
    while i < len(line):
        c = line[i]
        if quote:
            if c == "\\":
                out.append("  ")
                i += 2
                continue
            if c == quote:
                quote = None
            out.append(" ")
        elif c == "'" and i > 0 and line[i - 1].isalnum() and i + 1 < len(line) and line[i + 1].isalnum():
            out.append(c)  # a digit separator (1'000'000), not a character literal
        elif c in "\"'":
            quote = c
            out.append(" ")
        elif line.startswith("//", i):
            out.append(" " * (len(line) - i))
            break
        else:
            out.append(c)
        i += 1
    return "".join(out)[: len(line)]


def matching_paren(code, start):
    depth = 0
    for i in range(start, len(code)):
        if code[i] == "(":
            depth += 1
        elif code[i] == ")":
            depth -= 1
            if depth == 0:
                return i
    return -1


def sites(line, code):
    """(operator, replaced line, what) for every mutation the line allows."""
    out = []
    stripped = code.strip()
    if not stripped or stripped.startswith("#") or "static_assert" in code or "template" in code:
        return out
    for table, kind in ((REL, "rel"), (ARITH, "arith"), (LOGIC, "logic")):
        for find, repl in table.items():
            for m in re.finditer(re.escape(find), code):
                # " < " inside a template argument list or a stream is not a comparison.
                if kind == "rel" and find in (" < ", " > ") and ("<<" in code or ">>" in code):
                    continue
                mutated = line[: m.start()] + repl + line[m.end():]
                out.append((kind, mutated, f"'{find.strip()}' -> '{repl.strip()}'"))
    for m in NUMBER.finditer(code):
        text = m.group(1)
        if "[" in code[: m.start()][-2:]:
            continue  # an index or an array's size
        value = float(text.replace("'", ""))
        new = "1" if value == 0 else (f"{value * 2:g}" if "." in text or "e" in text else str(int(value) * 2))
        if "." in text and "." not in new and "e" not in new:
            new += ".0"
        out.append(("const", line[: m.start()] + new + line[m.end():], f"{text} -> {new}"))
    at = code.find("if (")
    if at >= 0:
        close = matching_paren(code, at + 3)
        cond_code = code[at + 4: close] if close > 0 else ""
        # A declaration in the condition (if (const auto x = ...)) or an init-statement cannot
        # be negated as it stands.
        declares = re.match(r"\s*(const\s|auto\s|std::|[A-Za-z_][\w:<>]*\s+[A-Za-z_]\w*\s*=)", cond_code) or ";" in cond_code
        if close > 0 and not declares:
            cond = line[at + 4: close]
            mutated = line[: at + 4] + "!(" + cond + ")" + line[close:]
            out.append(("neg", mutated, "condition negated"))
    if ASSIGN.match(code) and "const " not in code.split("=")[0] and "auto " not in code.split("=")[0] \
            and not re.match(r"^\s*(?:[\w:<>]+\s+)+[A-Za-z_]\w*\s*=", code):
        indent = line[: len(line) - len(line.lstrip())]
        out.append(("drop", indent + "(void)0;  // mutant: statement dropped", "assignment dropped"))
    if stripped == "return;":
        indent = line[: len(line) - len(line.lstrip())]
        out.append(("drop", indent + "(void)0;  // mutant: return dropped", "early return dropped"))
    return out


def functions_and_sites(path):
    """[(function, lineno, line, [(kind, mutated, what)])] for the lines inside functions."""
    lines = open(path, encoding="utf-8").read().split("\n")
    depth, function, result = 0, None, []
    in_block_comment = False
    for n, line in enumerate(lines, 1):
        if in_block_comment:
            if "*/" in line:
                in_block_comment = False
            continue
        if line.lstrip().startswith("/*"):
            in_block_comment = "*/" not in line
            continue
        code = code_mask(line)
        if depth == 0:
            m = FUNCTION.match(code)
            if m and "namespace" not in code:
                function = m.group(1)
        inside = depth > 0 and function is not None
        if inside:
            found = sites(line, code)
            if found:
                result.append((function, n, line, found))
        depth += code.count("{") - code.count("}")
        # A namespace's brace does not make a function body.
        if re.match(r"^\s*namespace\b.*\{", code) or code.strip().startswith("extern \"C\""):
            depth -= code.count("{") - code.count("}")
        if depth <= 0:
            depth = 0
    return lines, result


def listed_rules():
    """(file, find, replace) of every rule a list in tools/mutants/ holds."""
    listed = []
    folder = os.path.join(TOP, "tools", "mutants")
    for name in sorted(os.listdir(folder)):
        if not name.endswith(".txt"):
            continue
        file = find = None
        for line in open(os.path.join(folder, name), encoding="utf-8").read().split("\n"):
            if line.startswith("file: "):
                file = line[len("file: "):]
            elif line.startswith("find: ") and file:
                find = line[len("find: "):]
            elif line.startswith("replace: ") and find is not None:
                listed.append((file, find, line[len("replace: "):]))
    return listed


def seen_lines():
    """{(file, line)} that a list in tools/mutants/ already mutates."""
    return {(file, find) for file, find, _ in listed_rules()}


def run_mutations():
    """{(file, line, mutated line)} that a list in tools/mutants/ already holds."""
    return set(listed_rules())


def generate(layers, seed, per_function, skip=frozenset(), skip_mutations=frozenset()):
    rng = random.Random(seed)
    rules = []
    for layer in layers:
        root = os.path.join(TOP, "src", layer)
        files = sorted(os.path.join(d, f) for d, _, fs in os.walk(root) for f in fs if f.endswith(".cpp"))
        for path in files:
            rel = os.path.relpath(path, TOP)
            lines, found = functions_and_sites(path)
            text = "\n".join(lines)
            by_function = {}
            for function, n, line, options in found:
                if text.count(line) != 1 or (rel, line) in skip:
                    continue  # the find text must be unique in the file
                for kind, mutated, what in options:
                    if (rel, line, mutated) in skip_mutations:
                        continue
                    by_function.setdefault(function, []).append((n, line, mutated, kind, what))
            for function in sorted(by_function):
                choices = by_function[function]
                for n, line, mutated, kind, what in rng.sample(choices, min(per_function, len(choices))):
                    base = os.path.splitext(os.path.basename(rel))[0]
                    rules.append({
                        "name": f"gen-{layer}-{base}-{n}-{kind}",
                        "file": rel,
                        "find": line,
                        "replace": mutated,
                        "tests": SUITES[layer],
                        "why": f"generated ({kind}): {what} in {function}, line {n}",
                    })
    # Two operators on one line can give the same name: keep names unique.
    seen = {}
    for r in rules:
        seen[r["name"]] = seen.get(r["name"], 0) + 1
        if seen[r["name"]] > 1:
            r["name"] += f"-{seen[r['name']]}"
    return rules


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[1])
    parser.add_argument("--seed", type=int, default=20261224)
    parser.add_argument("--per-function", type=int, default=2)
    parser.add_argument("--layers", default="core,chip,service")
    parser.add_argument("--sample", type=int, default=0, help="then keep this many of them, seeded (0: all)")
    only = parser.add_mutually_exclusive_group()
    only.add_argument("--unseen", action="store_true", help="only lines no list in tools/mutants/ mutates yet")
    only.add_argument("--unrun", action="store_true", help="only mutations no list in tools/mutants/ holds yet")
    args = parser.parse_args()
    rules = generate(args.layers.split(","), args.seed, args.per_function,
                     seen_lines() if args.unseen else frozenset(),
                     run_mutations() if args.unrun else frozenset())
    if args.sample and args.sample < len(rules):
        rules = sorted(random.Random(args.seed + 1).sample(rules, args.sample), key=lambda r: (r["file"], r["name"]))
    out = sys.stdout
    out.write(f"# Generated by tools/mutants/generate.py --seed {args.seed} --per-function {args.per_function} "
              f"--layers {args.layers}{f' --sample {args.sample}' if args.sample else ''}"
              f"{' --unseen' if args.unseen else ''}{' --unrun' if args.unrun else ''}: do not edit.\n")
    for r in rules:
        out.write("\n")
        for key in ("name", "file", "find", "replace", "tests", "why"):
            out.write(f"{key}: {r[key]}\n")


if __name__ == "__main__":
    main()

#!/usr/bin/env python3
"""The cache key of one clang-tidy run (tools/static-analysis.sh): prints a SHA-256.

A file whose key has a clean run recorded need not be analysed again. The key is everything
the run's findings can depend on:
  - clang-tidy's version, the .clang-tidy file, the checks and the header filter;
  - the file's compile command from compile_commands.json;
  - the file as clang itself preprocesses it with that command, comments kept (NOLINT lives in
    comments) and line markers kept (NOLINTNEXTLINE and findings are by line), so every header
    it reads, project or system, is in the key with its content.
The clone's folder and the build folder are replaced by placeholders, so that two clones of
the same tree share keys. Exits non-zero (and prints nothing) when the file cannot be
preprocessed; the caller then simply runs clang-tidy.

Usage: tools/tidy-key.py BUILD_DIR TOP SOURCE CHECKS HEADER_FILTER
"""
import hashlib
import json
import shlex
import subprocess
import sys


def compile_arguments(build, source):
    with open(f"{build}/compile_commands.json", encoding="utf-8") as f:
        for entry in json.load(f):
            if entry["file"] == source:
                args = entry.get("arguments") or shlex.split(entry["command"])
                return entry["directory"], args
    return None, None


def preprocess_arguments(args):
    """The compile command turned into clang's preprocessor run: no output file, no -c."""
    out, skip = [], False
    for arg in args[1:]:
        if skip:
            skip = False
            continue
        if arg in ("-o", "-MF", "-MT", "-MQ"):
            skip = True
            continue
        if arg in ("-c", "-MD", "-MMD"):
            continue
        out.append(arg)
    return ["clang++-14", "-E", "-C", "-Wno-unknown-warning-option"] + out


def main():
    build, top, source, checks, header_filter = sys.argv[1:6]

    def normalised(text):
        return text.replace(build, "@BUILD@").replace(top, "@TOP@")

    directory, args = compile_arguments(build, source)
    if args is None:
        return 1
    digest = hashlib.sha256()
    version = subprocess.run(["clang-tidy-14", "--version"], capture_output=True, text=True, check=True).stdout
    with open(f"{top}/.clang-tidy", encoding="utf-8") as f:
        config = f.read()
    for part in (version, config, checks, normalised(header_filter), normalised(source),
                 normalised(" ".join(args))):
        digest.update(part.encode())
        digest.update(b"\0")
    run = subprocess.run(preprocess_arguments(args), cwd=directory, capture_output=True, check=False)
    if run.returncode != 0:
        return 1
    digest.update(normalised(run.stdout.decode("utf-8", "surrogateescape")).encode("utf-8", "surrogateescape"))
    print(digest.hexdigest())
    return 0


if __name__ == "__main__":
    sys.exit(main())

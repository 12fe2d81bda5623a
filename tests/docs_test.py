#!/usr/bin/env python3
"""Docs are code: every command block of README.md and docs/*.md runs as written.

Usage: docs_test.py SOURCE_DIR BUILD_DIR [DOC ...]

The rules, which a doc must follow (docs/architecture.md, "Docs that run"):
* Code is fenced (```), with a language: `sh` and `python` blocks are run; `text` (output,
  formulas), `csv`, `json`, `cmake`, `cpp` are shown only. An indented code block is an error
  (it would be neither run nor marked as output).
* Each document runs in a fresh directory, in its order: its `sh` blocks as one bash session
  (`set -euo pipefail`; variables carry over), each `python` block with the document's earlier
  `python` blocks before it (one Python session), so that a block uses only what the blocks
  before it made, or what the repository ships: the fresh directory has `build`, `examples`,
  `scripts` and `tests` linked from the source tree, `eocal` is on PATH and the module on
  PYTHONPATH.
* `sh ci` marks the README's set-up commands, which CI runs itself: each of their commands must
  be one that .ci/run runs (so the test does not run the tests).
* `sh slow` marks a block of minutes (the benchmarks): run only with EOCAL_DOC_TEST_SLOW=1,
  which .ci/run sets in a step of its own (so that ./scripts/test stays quick).
* docs/conventions.md is the contract, kept as ../shared has it: its one bare fence (a schema
  sketch) is shown only.
"""
import os
import re
import shutil
import subprocess
import sys
import tempfile

RUN = {"sh", "python"}
SHOWN = {"text", "csv", "json", "cmake", "cpp"}


def blocks_of(path):
    """The fenced blocks of a markdown file: (line, language, info, text); and the errors."""
    blocks, errors = [], []
    lines = open(path, encoding="utf-8").read().split("\n")
    i = 0
    while i < len(lines):
        line = lines[i]
        m = re.match(r"^```(.*)$", line)
        if m:
            info = m.group(1).strip().split()
            start = i + 1
            i += 1
            body = []
            while i < len(lines) and not lines[i].startswith("```"):
                body.append(lines[i])
                i += 1
            if i == len(lines):
                errors.append("%s:%d: an unclosed code fence" % (path, start))
            language = info[0] if info else ""
            if not language and os.path.basename(path) == "conventions.md":
                language = "text"
            if language not in RUN | SHOWN:
                errors.append("%s:%d: a code block needs a language (%s), not '%s'" %
                              (path, start, ", ".join(sorted(RUN | SHOWN)), language))
            blocks.append((start, language, info[1:], "\n".join(body)))
        elif line.startswith("    ") and line.strip() and (i == 0 or not lines[i - 1].strip()):
            errors.append("%s:%d: an indented code block: fence it with a language "
                          "(```sh to run it, ```text for output)" % (path, i + 1))
        i += 1
    return blocks, errors


def ci_commands(source):
    return [l.strip() for l in open(os.path.join(source, ".ci", "run")).read().split("\n")
            if l.strip() and not l.strip().startswith("#")]


def run_document(path, source, build, env):
    """Runs the blocks of one document in a fresh directory; returns the errors."""
    blocks, errors = blocks_of(path)
    if errors:
        return errors
    work = tempfile.mkdtemp(prefix="eocal_doc_")
    try:
        for name in ("build", "examples", "scripts", "tests"):
            target = build if name == "build" else os.path.join(source, name)
            os.symlink(target, os.path.join(work, name))
        shell, python = [], []
        for line, language, info, text in blocks:
            where = "%s:%d" % (os.path.relpath(path, source), line)
            if language == "sh" and "ci" in info:
                ci = ci_commands(source)
                for command in text.split("\n"):
                    command = command.split("#")[0].strip()
                    if command and not any(command in c for c in ci):
                        errors.append("%s: '%s' is a `sh ci` command that .ci/run does not run"
                                      % (where, command))
                continue
            if language == "sh" and "slow" in info and os.environ.get("EOCAL_DOC_TEST_SLOW") != "1":
                print("%s: a slow block, not run (EOCAL_DOC_TEST_SLOW=1 runs it)" % where)
                continue
            if language == "sh":
                shell.append("echo '@@ %s' >&2\n%s" % (where, text))
                script = "set -euo pipefail\n" + "\n".join(shell)
                # The session so far: earlier blocks run again silently, then this one.
                result = subprocess.run(["bash", "-c", script], cwd=work, env=env, text=True,
                                        capture_output=True, timeout=900)
                if result.returncode != 0:
                    errors.append("%s: the sh block failed (exit %d):\n%s" % (
                        where, result.returncode, tail(result.stdout + result.stderr)))
                    break
                # Later blocks see this one's effects (files) and variables: keep it in the
                # session, but do not run it again.
                shell[-1] = ShellReplay(text)
            elif language == "python":
                python.append("# %s\n%s" % (where, text))
                result = subprocess.run([sys.executable, "-c", "\n".join(python)], cwd=work,
                                        env=env, text=True, capture_output=True, timeout=900)
                if result.returncode != 0:
                    errors.append("%s: the python block failed (exit %d):\n%s" % (
                        where, result.returncode, tail(result.stdout + result.stderr)))
                    break
        return errors
    finally:
        shutil.rmtree(work, ignore_errors=True)


class ShellReplay(str):
    """A shell block already run: only its variable assignments are replayed."""

    def __new__(cls, text):
        kept = [l for l in text.split("\n")
                if re.match(r"^\s*(export\s+)?[A-Za-z_][A-Za-z0-9_]*=[^=]", l)
                and not re.search(r"\s(eocal|\$E|build/bin/eocal)\s", l)]
        return str.__new__(cls, "\n".join(kept))


def tail(text, lines=25):
    return "\n".join(text.rstrip().split("\n")[-lines:])


def main(argv):
    source, build = os.path.abspath(argv[1]), os.path.abspath(argv[2])
    docs = argv[3:] or (["README.md"] + sorted(
        os.path.join("docs", f) for f in os.listdir(os.path.join(source, "docs"))
        if f.endswith(".md")))
    env = dict(os.environ)
    env["PATH"] = os.path.join(build, "bin") + os.pathsep + env.get("PATH", "")
    env["PYTHONPATH"] = os.path.join(build, "python")
    env["EOCAL_BINARY"] = os.path.join(build, "bin", "eocal")
    failures = []
    for doc in docs:
        errors = run_document(os.path.join(source, doc), source, build, env)
        print("%s: %s" % (doc, "ok" if not errors else "%d error(s)" % len(errors)))
        failures += errors
    for f in failures:
        print(f)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))

#!/usr/bin/env python3
"""ctest's docs.RelativeLinksResolve: every relative link in README.md, CONTRIBUTING.md,
data/README.md and docs/*.md points at an existing file (and, with a #fragment, at a heading of that file, by
GitHub's anchor rule), and none of them cites an issue number ("issue 9", "issues 4 and 5"):
the docs state behaviour, not history. And docs/testing.md's component table cannot go stale:
every C++ test file of tests/unit and tests/e2e is named there with exactly its suites, every
file it names exists, and the folder rule holds (a file that runs the program or a whole run is
in e2e/, every other in unit/). Usage: docs_links_test.py SOURCE_DIR"""

import os
import re
import sys

LINK = re.compile(r"\]\(([^)\s]+)(?:\s+\"[^\"]*\")?\)")
ISSUE = re.compile(r"\bissues?\s+#?\d+", re.IGNORECASE)


def prose_lines(text, keep_code=False):
    """(line number, line) outside fenced code blocks, with inline code spans removed unless
    keep_code (a heading's anchor keeps their text)."""
    fenced = False
    for number, line in enumerate(text.split("\n"), 1):
        if line.lstrip().startswith("```"):
            fenced = not fenced
            continue
        if not fenced:
            yield number, line if keep_code else re.sub(r"`[^`]*`", "", line)


def anchors(path):
    """GitHub's heading anchors of a Markdown file: lower case, punctuation other than '-' and
    '_' dropped, spaces to '-', repeats numbered -1, -2, ..."""
    seen, out = {}, set()
    with open(path, encoding="utf-8") as f:
        for _, line in prose_lines(f.read(), keep_code=True):
            m = re.match(r"#{1,6}\s+(.*?)\s*#*\s*$", line)
            if not m:
                continue
            text = re.sub(r"\[([^\]]*)\]\([^)]*\)", r"\1", m.group(1))  # a link: its text
            slug = re.sub(r"[^\w\- ]", "", text.lower()).replace(" ", "-")
            n = seen.get(slug, 0)
            seen[slug] = n + 1
            out.add(slug if n == 0 else f"{slug}-{n}")
    return out


def check(root):
    files = [os.path.join(root, name) for name in ("README.md", "CONTRIBUTING.md",
                                                       "data/README.md")]
    docs = os.path.join(root, "docs")
    if os.path.isdir(docs):
        files += sorted(os.path.join(docs, n) for n in os.listdir(docs) if n.endswith(".md"))
    problems, links = [], 0
    for path in files:
        if not os.path.isfile(path):
            problems.append(f"{os.path.relpath(path, root)}: missing")
            continue
        with open(path, encoding="utf-8") as f:
            text = f.read()
        # Code spans are kept for the issue check: `issue 9` is still an issue number.
        for number, line in enumerate(text.split("\n"), 1):
            for m in ISSUE.finditer(line):
                problems.append(f"{os.path.relpath(path, root)}:{number}: cites '{m.group(0)}'")
        for number, line in prose_lines(text):
            for m in LINK.finditer(line):
                target = m.group(1)
                if re.match(r"[a-z][a-z0-9+.-]*:", target):  # http:, https:, mailto:
                    continue
                links += 1
                file_part, _, fragment = target.partition("#")
                resolved = (os.path.normpath(os.path.join(os.path.dirname(path), file_part))
                            if file_part else path)
                where = f"{os.path.relpath(path, root)}:{number}: '{target}'"
                if not os.path.exists(resolved):
                    problems.append(f"{where}: no such file")
                elif fragment and (not resolved.endswith(".md") or
                                   fragment not in anchors(resolved)):
                    problems.append(f"{where}: no heading with that anchor")
    return problems, links, len(files)


TEST_FOLDERS = ("unit", "e2e")
# A test file runs the program (or a whole run in-process) when it calls one of these.
RUNS_THE_PROGRAM = re.compile(r"\b(?:runCli|spawn|runGenerate)\s*\(|\bHANDSYNTH_CLI\b")
SUITE = re.compile(r"^\s*TEST(?:_F|_P)?\(\s*(\w+)\s*,", re.MULTILINE)
TABLE_ENTRY = re.compile(r"`((?:%s)/[\w.-]+\.cpp)`(?:\s*\[([^\]]*)\])?" % "|".join(TEST_FOLDERS))


def check_test_table(root):
    """docs/testing.md's component table against tests/unit and tests/e2e: (problems, the
    number of test files)."""
    tests = os.path.join(root, "tests")
    on_disk = {}
    for folder in TEST_FOLDERS:
        path = os.path.join(tests, folder)
        for name in sorted(os.listdir(path)) if os.path.isdir(path) else []:
            if name.endswith(".cpp"):
                with open(os.path.join(path, name), encoding="utf-8") as f:
                    on_disk[f"{folder}/{name}"] = f.read()
    problems = []
    doc = os.path.join(root, "docs", "testing.md")
    with open(doc, encoding="utf-8") as f:
        text = f.read()
    start = text.find("## Component -> test file")
    end = text.find("\n## ", start + 1)
    if start < 0:
        return ["docs/testing.md: no section 'Component -> test file'"], len(on_disk)
    named = {}  # file -> the suites the table gives it, over every row naming it
    for line in text[start:end if end > 0 else len(text)].split("\n"):
        if not line.startswith("|"):
            continue
        for m in TABLE_ENTRY.finditer(line):
            suites = {s.strip() for s in (m.group(2) or "").split(",") if s.strip()}
            named.setdefault(m.group(1), set()).update(suites)
    for name in sorted(set(named) - set(on_disk)):
        problems.append(f"docs/testing.md: names tests/{name}, which does not exist")
    for name, source in sorted(on_disk.items()):
        if name not in named:
            problems.append(f"tests/{name}: not in docs/testing.md's component table")
            continue
        suites = set(SUITE.findall(source))
        if named[name] != suites:
            problems.append(f"docs/testing.md: tests/{name} has suites "
                            f"[{', '.join(sorted(suites))}], the table says "
                            f"[{', '.join(sorted(named[name]))}]")
        runs = bool(RUNS_THE_PROGRAM.search(source))
        if name.startswith("unit/") and runs:
            problems.append(f"tests/{name}: runs the program or a whole run: it belongs in e2e/")
        if name.startswith("e2e/") and not runs:
            problems.append(f"tests/{name}: runs neither the program nor a whole run: it belongs "
                            "in unit/")
    return problems, len(on_disk)


def main():
    root = sys.argv[1] if len(sys.argv) > 1 else "."
    problems, links, files = check(root)
    table_problems, test_files = check_test_table(root)
    problems += table_problems
    for p in problems:
        print(p)
    print(f"{links} relative links in {files} files, {test_files} test files in "
          f"docs/testing.md, {len(problems)} problem(s)")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())

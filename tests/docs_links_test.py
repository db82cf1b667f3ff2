#!/usr/bin/env python3
"""ctest's docs.RelativeLinksResolve: every relative link in README.md, CONTRIBUTING.md,
data/README.md and docs/*.md points at an existing file (and, with a #fragment, at a heading of that file, by
GitHub's anchor rule), and none of them cites an issue number ("issue 9", "issues 4 and 5"):
the docs state behaviour, not history. Usage: docs_links_test.py SOURCE_DIR"""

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


def main():
    root = sys.argv[1] if len(sys.argv) > 1 else "."
    problems, links, files = check(root)
    for p in problems:
        print(p)
    print(f"{links} relative links in {files} files, {len(problems)} problem(s)")
    return 1 if problems else 0


if __name__ == "__main__":
    sys.exit(main())

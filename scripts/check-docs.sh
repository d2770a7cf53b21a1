#!/usr/bin/env bash
# Fails (exit 1, one line per problem) on a dead link or anchor in README.md and docs/, and on a
# comment that points at a place that is not there:
#   - every relative Markdown link of README.md and docs/*.md: the file exists, and its #anchor is
#     a heading of that file (GitHub's anchors: lower case, punctuation dropped, spaces -> '-',
#     a repeated heading gets -1, -2, ...);
#   - every docs/NAME.md[#anchor] named in the sources (C++, CMake, shell, Python, JavaScript):
#     the file and the anchor exist; every source file a source or a page names by its path
#     (runtime/waveform.h, tests/faults/faults_test.sh, ...) exists;
#   - no source names a README section (`README.md, "..."`: the depth moved to docs/), and no
#     source or page cites "SPEC" (a file outside the repository: the design is in docs/).
# Hand-written because no checker at hand validates anchors across Markdown files (e.g.
# markdown-link-check checks the files only: tcort/markdown-link-check#212).
# Usage: scripts/check-docs.sh [REPO_DIR]   (default: this script's repository)
set -euo pipefail
repo="${1:-$(dirname "$0")/..}"
cd "$repo"
exec python3 - <<'EOF'
import pathlib, re, subprocess, sys

def slug(heading):
    text = re.sub(r"\[([^\]]*)\]\([^)]*\)", r"\1", heading)  # a link in a heading: its text
    text = text.strip().lower()
    text = re.sub(r"[^\w\- ]", "", text)
    return text.replace(" ", "-")

anchors_of = {}
def anchors(path):
    if path not in anchors_of:
        seen, found, fenced = {}, set(), False
        for line in path.read_text(encoding="utf-8").splitlines():
            if line.startswith("```"):
                fenced = not fenced
                continue
            m = None if fenced else re.match(r"#{1,6}\s+(.*?)\s*#*\s*$", line)
            if not m:
                continue
            base = slug(m.group(1))
            n = seen.get(base, 0)
            seen[base] = n + 1
            found.add(base if n == 0 else f"{base}-{n}")
        anchors_of[path] = found
    return anchors_of[path]

problems = []
def check_target(where, base_dir, target):
    path_text, _, anchor = target.partition("#")
    path = (base_dir / path_text).resolve() if path_text else None
    if path is not None and not path.exists():
        problems.append(f"{where}: {target}: no such file")
        return
    if anchor:
        page = path if path is not None else None
        if page is None or page.suffix != ".md":
            return
        if anchor not in anchors(page):
            problems.append(f"{where}: {target}: no heading with anchor #{anchor} in "
                            f"{page.relative_to(pathlib.Path.cwd())}")

root = pathlib.Path.cwd().resolve()
pages = [root / "README.md"] + sorted((root / "docs").glob("*.md"))
link = re.compile(r"\[[^\]]*\]\(([^)\s]+)(?:\s+\"[^\"]*\")?\)")
for page in pages:
    fenced = False
    for number, line in enumerate(page.read_text(encoding="utf-8").splitlines(), 1):
        if line.startswith("```"):
            fenced = not fenced
        if fenced:
            continue
        for m in link.finditer(line):
            target = m.group(1)
            if re.match(r"[a-z]+:", target):
                continue  # http:, https:, mailto:
            where = f"{page.relative_to(root)}:{number}"
            if target.startswith("#"):
                check_target(where, page.parent, page.name + target)
            else:
                check_target(where, page.parent, target)

files = subprocess.run(["git", "ls-files", "--cached", "--others", "--exclude-standard"],
                       capture_output=True, text=True, check=True).stdout.split()
source = re.compile(r"(\.(cpp|h|hpp|sh|py|js|cmake)|CMakeLists\.txt)$")
doc_reference = re.compile(r"\bdocs/([A-Za-z0-9_-]+\.md)(#[A-Za-z0-9_-]+)?")
readme_section = re.compile(r"README(\.md)?,?\s*(\"|$)")
spec_section = re.compile(r"\bSPEC(\.md)?\b")
folders = "|".join(sorted(p.name for p in root.iterdir() if p.is_dir() and not p.name.startswith(".")
                          and p.name not in ("build", "docs", "runs")))
file_reference = re.compile(r"(?<![\w/.-])((?:" + folders + r")/[A-Za-z0-9_./-]*[A-Za-z0-9_-]\."
                            r"(?:h|cpp|py|sh|idl|js|toml|json|txt))\b")
def check_file(where, name):
    generated = name.startswith("idl/") and name.endswith(".h")  # fastddsgen's, in the build tree
    if not generated and not (root / name).exists():
        problems.append(f"{where}: {name}: no such file")
for page in pages:
    for number, line in enumerate(page.read_text(encoding="utf-8").splitlines(), 1):
        where = f"{page.relative_to(root)}:{number}"
        for m in file_reference.finditer(line):
            check_file(where, m.group(1))
        if spec_section.search(line):
            problems.append(f"{where}: cites SPEC, which is not in the repository; cite docs/")
for name in files:
    if (not source.search(name) or name.startswith(("web/node_modules/", "build/")) or
            name in ("scripts/check-docs.sh", "tests/check_docs_test.sh")):  # their examples
        continue
    path = root / name
    if not path.is_file():
        continue
    try:
        text = path.read_text(encoding="utf-8")
    except UnicodeDecodeError:
        continue
    for number, line in enumerate(text.splitlines(), 1):
        where = f"{name}:{number}"
        for m in doc_reference.finditer(line):
            check_target(where, root, "docs/" + m.group(1) + (m.group(2) or ""))
        for m in file_reference.finditer(line):
            check_file(where, m.group(1))
        if readme_section.search(line):
            problems.append(f"{where}: names a README section; name the doc in docs/ instead")
        if spec_section.search(line):
            problems.append(f"{where}: cites SPEC, which is not in the repository; cite docs/")

for problem in problems:
    print(f"check-docs: {problem}")
print(f"check-docs: {len(pages)} pages, {len(files)} files: "
      f"{len(problems)} problem{'s' if len(problems) != 1 else ''}")
sys.exit(1 if problems else 0)
EOF

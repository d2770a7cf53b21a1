#!/usr/bin/env bash
# scripts/check-docs.sh passes on the repository, and fails naming the place on each kind of
# problem it is there for, in a scratch copy: a dead link, a dead anchor, a source comment that
# names a README section, one that cites SPEC, a docs/ page or a source file that does not exist.
#   check_docs_test.sh REPO_DIR
set -euo pipefail
repo="$1"
check="$repo/scripts/check-docs.sh"
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }

bash "$check" "$repo" > "$work/repo.out" || { cat "$work/repo.out"; fail "the repository has problems"; }

# A scratch repository: one page, one doc, one source.
make_scratch() {
  rm -rf "$work/s" && mkdir -p "$work/s/docs" "$work/s/runtime"
  printf '# Top\n\nSee [the doc](docs/a.md#second-part).\n' > "$work/s/README.md"
  printf '# A\n\n## Second part\n\ntext\n' > "$work/s/docs/a.md"
  printf '// Fine: docs/a.md#second-part, runtime/x.h\n' > "$work/s/runtime/x.h"
  git -C "$work/s" init -q
}
expect_problem() {  # expect_problem WHAT TEXT
  if bash "$check" "$work/s" > "$work/s.out"; then fail "$1: check-docs passed"; fi
  grep -qF -- "$2" "$work/s.out" || { cat "$work/s.out"; fail "$1: no line with '$2'"; }
}

make_scratch
bash "$check" "$work/s" > "$work/s.out" || { cat "$work/s.out"; fail "the clean scratch copy"; }
make_scratch; sed -i 's#docs/a.md#docs/b.md#' "$work/s/README.md"
expect_problem "a dead link" "README.md:3: docs/b.md#second-part: no such file"
make_scratch; sed -i 's/## Second part/## Other part/' "$work/s/docs/a.md"
expect_problem "a dead anchor" "no heading with anchor #second-part in docs/a.md"
make_scratch; printf '// (README.md, "Over DDS")\n' >> "$work/s/runtime/x.h"
expect_problem "a README section" "runtime/x.h:2: names a README section"
make_scratch; printf '// (SPEC 3a)\n' >> "$work/s/runtime/x.h"
expect_problem "SPEC" "runtime/x.h:2: cites SPEC"
make_scratch; printf '// docs/gone.md\n' >> "$work/s/runtime/x.h"
expect_problem "a missing doc" "runtime/x.h:2: docs/gone.md: no such file"
make_scratch; printf '// runtime/gone.cpp\n' >> "$work/s/runtime/x.h"
expect_problem "a missing source" "runtime/x.h:2: runtime/gone.cpp: no such file"
echo "check_docs: 1 passed, 0 failed (7 cases)"

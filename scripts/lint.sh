#!/usr/bin/env bash
# Lint and type-check with the configuration of pyproject.toml: ruff check (pyflakes,
# pycodestyle, isort, bugbear, pyupgrade, complexity) and mypy (its `files`: the public
# modules). Runs both, prints what each found, and exits non-zero if either did. .ci/run runs
# it before the tests. Formatting is not enforced: the code keeps its own line breaks.
#   bash scripts/lint.sh            # the whole repository
#   bash scripts/lint.sh dimsym     # ruff on some paths only (mypy keeps its `files`)
set -uo pipefail
cd "$(dirname "$0")/.."
for tool in ruff mypy; do
    command -v "$tool" >/dev/null || { echo "lint.sh: $tool not found: pip install -e '.[test]'" >&2; exit 2; }
done
paths=("${@:-.}")
status=0
echo "== ruff check ${paths[*]}"
ruff check "${paths[@]}" || status=1
echo "== mypy (pyproject's files)"
mypy || status=1
exit "$status"

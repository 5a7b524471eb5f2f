#!/usr/bin/env bash
# Apply the repository's formatters (ruff for Python, clang-format for C++).
set -euo pipefail
cd "$(dirname "${BASH_SOURCE[0]}")/.."
source tools/env.sh
ruff format . && ruff check --fix --quiet .
git ls-files -z '*.cpp' '*.h' '*.hpp' | xargs -0 -r clang-format -i

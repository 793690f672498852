#!/usr/bin/env bash
# Applies clang-format (the committed .clang-format) to every C++ file of the project.
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
git ls-files '*.cpp' '*.hpp' | xargs clang-format -i

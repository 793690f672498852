#!/usr/bin/env bash
# Writes the README's table of every option of every program and subcommand (between its
# "options:begin" and "options:end" markers), from the programs' own --help, so it cannot drift:
# test_command_line checks the README against them.
#   scripts/command-lines.sh [BUILD_DIR]    (default build/)
#   FOVEA_COMMAND_LINES_OUT=FILE            write the table alone to FILE instead
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
build="${1:-$root/build}"
out="${FOVEA_COMMAND_LINES_OUT:-}"
table="$(mktemp)"
trap 'rm -f "$table"' EXIT

# "PROGRAM ARGS" as the table names it, then the command that prints its help.
commands=(
  "fovea-server|$build/server/fovea-server --help"
  "fovea-client|$build/client/fovea-client --help"
  "fovea-client list|$build/client/fovea-client list --help"
  "fovea-client replay|$build/client/fovea-client replay --help"
  "fovea-client map|$build/client/fovea-client map --help"
  "fovea-view|$build/client/app/view/fovea-view --help"
  "fovea-view map|$build/client/app/view/fovea-view map --help"
  "fovea-tool info|$build/common/tool/fovea-tool info --help"
  "fovea-tool transform|$build/common/tool/fovea-tool transform --help"
  "fovea-tool convert|$build/common/tool/fovea-tool convert --help"
  "fovea-tool foveate|$build/common/tool/fovea-tool foveate --help"
)

{
  echo "| program | option | meaning |"
  echo "|---|---|---|"
  for entry in "${commands[@]}"; do
    name="${entry%%|*}"
    cmd="${entry#*|}"
    # CLI11's help: "  SPEC  meaning", the meaning on the next line when SPEC is long.
    $cmd | awk -v name="$name" '
      /^[A-Za-z]+:$/ { section = $0; next }
      section != "Options:" && section != "Positionals:" { next }
      /^  [^ ]/ {
        if (spec != "") print_row()
        line = substr($0, 3)
        split_at = match(line, /   +/)
        if (split_at > 0) { spec = substr(line, 1, split_at - 1); meaning = substr(line, split_at); }
        else { spec = line; meaning = "" }
        gsub(/^ +| +$/, "", meaning)
        next
      }
      /^      +[^ ]/ { m = $0; gsub(/^ +| +$/, "", m); meaning = meaning (meaning == "" ? "" : " ") m; next }
      END { if (spec != "") print_row() }
      function print_row() {
        gsub(/\|/, "\\|", spec); gsub(/\|/, "\\|", meaning)
        printf "| %s | `%s` | %s |\n", name, spec, meaning
        spec = ""; meaning = ""
      }'
  done
} > "$table"
if [ -n "$out" ]; then
  cp "$table" "$out"
  echo "command-lines: wrote $out"
  exit 0
fi
readme="$root/README.md"
grep -q '^<!-- options:begin -->$' "$readme" && grep -q '^<!-- options:end -->$' "$readme" ||
  { echo "command-lines: $readme has no options:begin/options:end markers" >&2; exit 1; }
awk -v table="$table" '
  /^<!-- options:begin -->$/ { print; while ((getline line < table) > 0) print line; skip = 1; next }
  /^<!-- options:end -->$/ { skip = 0 }
  !skip { print }' "$readme" > "$readme.new"
mv "$readme.new" "$readme"
echo "command-lines: wrote the options table in $readme"

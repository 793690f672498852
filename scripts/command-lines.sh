#!/usr/bin/env bash
# Writes docs/command-lines.md: every option of every program and subcommand, from the
# programs' own --help (so it cannot drift: test_command_line checks the file against them).
#   scripts/command-lines.sh [BUILD_DIR]    (default build/)
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"
build="${1:-$root/build}"
out="${FOVEA_COMMAND_LINES_OUT:-$root/docs/command-lines.md}"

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
  echo "# Command lines"
  echo
  echo "Every option of every program, as its \`--help\` says (made by \`scripts/command-lines.sh\`;"
  echo "the tests fail when a program has an option this table lacks). The rules all four share:"
  echo "exit 0 ok, 1 failure (a file, a server, a stream), 2 usage (a bad option or value, or a"
  echo "name or fovea the server refuses); one line on stderr naming the program and what is wrong;"
  echo "durations with a unit (\`250ms\`, \`30s\`, \`2min\`, \`1h\`), a bare number meaning seconds."
  echo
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
} > "$out"
echo "command-lines: wrote $out"

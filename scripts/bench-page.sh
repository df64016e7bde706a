# Sourced by scripts/bench-*.sh, from the repository's top: `bench_page NAME TITLE REPORT SEE [NOTE]`
# (re)writes docs/bench/NAME.md, the report the bench printed (the file REPORT) under a generated
# header: the date, the host and the commit it was measured at. SEE is markdown that links the
# page to the docs that explain it; NOTE, if any, a line after the header (e.g. the OLD build).
bench_page() {
  local name=$1 title=$2 report=$3 see=$4 note=${5:-} page=docs/bench/$1.md cpu commit
  cpu=$(awk -F': *' '/^model name/ { print $2; exit }' /proc/cpuinfo 2>/dev/null || true)
  commit=$(git rev-parse --short HEAD 2>/dev/null || echo unknown)
  git diff --quiet HEAD 2>/dev/null || commit="$commit (with changes not committed)"
  mkdir -p docs/bench
  {
    echo "# Bench: $title"
    echo
    echo "[← README](../../README.md) · [the docs' pages](../../README.md#documentation) · $see"
    echo
    echo "Written by scripts/bench-$name.sh on $(date -u +%F), host: $(uname -srm), $(nproc) CPUs, ${cpu:-CPU model unknown}, commit: $commit"
    if [ -n "$note" ]; then echo; echo "$note"; fi
    echo
    # The report's own title becomes the page's first section.
    sed '1s/^# /## /' "$report"
  } > "$page.tmp"
  mv "$page.tmp" "$page"
  echo "wrote $page" >&2
}

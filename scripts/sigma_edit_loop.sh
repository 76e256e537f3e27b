#!/usr/bin/env bash
# The σ-edit loop, timed: what a user waits for after changing one constant of a shaping
# function. From the workspace root (or anywhere: it finds the root from its own path):
#
#     scripts/sigma_edit_loop.sh
#
# 1. Warm-up, not part of the loop: `cargo build --release -p slung-codegen` (what `cargo regen` runs),
#    `cargo build --release -p slung` and the flight build, so that the loop starts from a warm
#    target directory (close to 0 s when it already is; a first run builds everything).
# 2. The edit, in a scratch copy of derivations/ (the tree's derivations/ is never touched):
#    σ of the `smooth` shaping set, s/√(1 + s²) → s/√(1.0625 + s²). It reaches both
#    generated/src/load.rs and load_quadrotor.rs (`smooth` is a shaping set of both systems).
# 3. `cargo regen --derivations SCRATCH --out generated/src`, timed, and how many lines of each
#    generated file it changed.
# 4. `cargo build --release -p slung --timings`, timed, with each crate's compile seconds from
#    cargo's timing report (target/cargo-timings/cargo-timing.html; stable cargo writes no JSON
#    report).
# 5. `cargo build --locked --release --timings` in flight/ (thumbv7em-none-eabihf), likewise.
# 6. The breakdown. On exit (normal, error or Ctrl-C) generated/src is put back byte for byte
#    from a copy taken before the regen and checked against it (and `git status` of
#    derivations/ and generated/ against the one before), so the tree is as it was. The restored
#    files are new to cargo (their mtimes are new), so the next build rebuilds the generated
#    crate: never a binary built from the edit that looks up to date.
#
# The figures are wall-clock seconds on this machine at this load: the load average is printed
# beside them.
#
# For the restore test (tests/sigma_edit_loop.rs) and for debugging:
#   SIGMA_EDIT_STOP=after-regen   stop after step 3 (no builds, no warm-up), restore, exit 0;
#   SIGMA_EDIT_STOP=fail          the same, but exit 3 as a failing step would (the restore on
#                                 the error path);
#   SIGMA_EDIT_SLUNG=PATH         regenerate with this `slung` binary instead of `cargo regen`.
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$ROOT"
OUT="$ROOT/generated/src"
STOP="${SIGMA_EDIT_STOP:-}"
SLUNG="${SIGMA_EDIT_SLUNG:-}"
case "$STOP" in "" | after-regen | fail) ;; *)
  echo "SIGMA_EDIT_STOP must be after-regen or fail, not '$STOP'" >&2
  exit 2
  ;;
esac

# The edit: one constant of σ in `mod smooth` of derivations/shaping.rs.
EDIT_FILE=shaping.rs
EDIT_FROM='        s / (1.0 + s * s).sqrt()'
EDIT_TO='        s / (1.0625 + s * s).sqrt()'

now() { date +%s.%N; }
seconds() { awk -v a="$1" -v b="$2" 'BEGIN { printf "%.1f", b - a }'; }
loadavg() { cut -d' ' -f1-3 /proc/loadavg 2>/dev/null || uptime; }

git_state() {
  if git -C "$ROOT" rev-parse --is-inside-work-tree >/dev/null 2>&1; then
    git -C "$ROOT" status --porcelain -- derivations generated
  fi
}

# The folders of regen's atomic swap beside generated/src (left by an interrupted regen).
leftovers() {
  (
    shopt -s nullglob
    printf '%s\n' "$ROOT"/generated/.src.regen-* "$ROOT"/generated/.src.old-*
  )
}

SCRATCH="$(mktemp -d "${TMPDIR:-/tmp}/sigma-edit.XXXXXX")"
BACKUP="$SCRATCH/generated-src"
GIT_BEFORE="$(git_state)"
leftovers >"$SCRATCH/leftovers-before"
cp -R "$OUT" "$BACKUP"
TOUCHED=0 # set just before the regen: until then generated/src is as it was

restore() {
  local status=$?
  set +e
  trap - EXIT INT TERM HUP
  if [ "$TOUCHED" = 0 ]; then
    rm -rf "$SCRATCH"
    exit "$status"
  fi
  # cp without -p: the restored files get new mtimes, so cargo rebuilds from them.
  rm -rf "$OUT" && cp -R "$BACKUP" "$OUT"
  leftovers | while read -r d; do
    grep -qxF "$d" "$SCRATCH/leftovers-before" || rm -rf "$d"
  done
  if ! diff -rq "$BACKUP" "$OUT" >/dev/null || [ "$(git_state)" != "$GIT_BEFORE" ]; then
    echo "sigma_edit_loop: generated/src (or git status of derivations/, generated/) is NOT as" \
      "before; the copy taken before the edit is $BACKUP" \
      "(rm -rf generated/src && cp -R $BACKUP generated/src)" >&2
    exit 1
  fi
  rm -rf "$SCRATCH"
  echo "restored: generated/src is byte for byte as before; derivations/ was not touched"
  exit "$status"
}
trap restore EXIT
trap 'exit 130' INT
trap 'exit 143' TERM
trap 'exit 129' HUP

LOAD_START="$(loadavg)"
TOTAL_START="$(now)"

if [ -z "$STOP" ]; then
  echo "== warm-up (not part of the loop): cargo build --release -p slung-codegen, -p slung, flight/"
  t0="$(now)"
  cargo build --quiet --release -p slung-codegen
  cargo build --quiet --release -p slung
  (cd flight && cargo build --quiet --locked --release)
  WARM="$(seconds "$t0" "$(now)")"
  echo "   ${WARM} s"
  LOAD_START="$(loadavg)"
  TOTAL_START="$(now)"
fi

echo "== edit: derivations/$EDIT_FILE (scratch copy), mod smooth's σ: s/√(1 + s²) → s/√(1.0625 + s²)"
cp -R "$ROOT/derivations" "$SCRATCH/derivations"
EDITED="$SCRATCH/derivations/$EDIT_FILE"
if [ "$(grep -cxF -- "$EDIT_FROM" "$EDITED")" != 1 ]; then
  echo "sigma_edit_loop: the line to edit is not in derivations/$EDIT_FILE once:" >&2
  echo "$EDIT_FROM" >&2
  exit 1
fi
awk -v from="$EDIT_FROM" -v to="$EDIT_TO" '$0 == from { $0 = to } { print }' \
  "$ROOT/derivations/$EDIT_FILE" >"$EDITED"

echo "== regen"
TOUCHED=1
t0="$(now)"
if [ -n "$SLUNG" ]; then
  "$SLUNG" regen --derivations "$SCRATCH/derivations" --out "$OUT" >"$SCRATCH/regen.log"
else
  cargo regen --derivations "$SCRATCH/derivations" --out "$OUT" >"$SCRATCH/regen.log"
fi
REGEN="$(seconds "$t0" "$(now)")"
GENERATOR="$(sed -n 's/^generated [0-9]* files in \([0-9.]*\) s$/\1/p' "$SCRATCH/regen.log")"
echo "   ${REGEN} s (the generator itself: ${GENERATOR:-?} s)"
# How much of each generated file the one constant changed (lines added by the diff).
CHANGED_ANY=0
for f in "$BACKUP"/*.rs; do
  name="$(basename "$f")"
  changed="$(diff "$f" "$OUT/$name" | grep -c '^>' || true)"
  if [ "$changed" != 0 ]; then
    CHANGED_ANY=1
    lines="$(wc -l <"$f")"
    awk -v c="$changed" -v n="$lines" -v f="$name" 'BEGIN {
      printf "   generated/src/%s: %d of %d lines changed (%.2f %%)\n", f, c, n, 100 * c / n
    }'
  fi
done
if [ "$CHANGED_ANY" = 0 ]; then
  echo "sigma_edit_loop: the edit changed no generated file" >&2
  exit 1
fi

case "$STOP" in
  after-regen) exit 0 ;;
  fail) exit 3 ;;
esac

# The units of cargo's timing report that were compiled: name, target, seconds (of which
# codegen), slowest first.
unit_times() {
  if ! command -v python3 >/dev/null 2>&1; then
    echo "      (per crate: python3 is needed to read $1)"
    return
  fi
  python3 - "$1" <<'EOF'
import json, re, sys
html = open(sys.argv[1], encoding="utf-8").read()
units = json.loads(re.search(r"const UNIT_DATA = (\[.*?\n\]);", html, re.S).group(1))
rebuilt = [u for u in units if u["duration"] >= 0.05]
for u in sorted(rebuilt, key=lambda u: -u["duration"]):
    codegen = dict(u.get("sections") or []).get("codegen")
    part = f" (codegen {codegen['end'] - codegen['start']:.1f} s)" if codegen else ""
    target = u["target"].strip() or "lib"
    print(f"      {u['name']:<16} {target:<22} {u['duration']:>6.1f} s{part}")
print(f"      ({len(units) - len(rebuilt)} more units up to date or under 0.05 s)")
EOF
}

echo "== cargo build --release -p slung --timings"
t0="$(now)"
cargo build --quiet --release -p slung --timings 2>"$SCRATCH/build.log" || {
  cat "$SCRATCH/build.log" >&2
  exit 1
}
BUILD="$(seconds "$t0" "$(now)")"
echo "   ${BUILD} s"
BUILD_UNITS="$(unit_times target/cargo-timings/cargo-timing.html)"

echo "== flight/: cargo build --locked --release --timings (thumbv7em-none-eabihf)"
t0="$(now)"
(cd flight && cargo build --quiet --locked --release --timings) 2>"$SCRATCH/flight.log" || {
  cat "$SCRATCH/flight.log" >&2
  exit 1
}
FLIGHT="$(seconds "$t0" "$(now)")"
echo "   ${FLIGHT} s"
FLIGHT_UNITS="$(unit_times target/flight/cargo-timings/cargo-timing.html)"

TOTAL="$(seconds "$TOTAL_START" "$(now)")"
cat <<EOF

σ-edit loop ($(nproc 2>/dev/null || echo '?') cores; load average $LOAD_START at the start, $(loadavg) at the end)
  cargo regen                              ${REGEN} s (generator ${GENERATOR:-?} s)
  cargo build --release -p slung           ${BUILD} s wall; per crate (compile seconds):
$BUILD_UNITS
  flight/ cargo build --release            ${FLIGHT} s wall; per crate:
$FLIGHT_UNITS
  total (regen + both builds)              ${TOTAL} s
EOF

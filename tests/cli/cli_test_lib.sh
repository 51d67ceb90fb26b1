# Shared helpers of the CLI test scripts (sourced, not run). Each check counts as passed or
# failed; finish prints the "N passed, N failed" line and sets the exit status.
cli=${ANACAL_CLI:?ANACAL_CLI must point at anacal-cli}
py=${ANACAL_PYTHON:-/usr/bin/python3}
work=$(mktemp -d); trap 'rm -rf "$work"' EXIT
passed=0; failed=0

pass() { passed=$((passed + 1)); }
fail() { failed=$((failed + 1)); echo "FAIL $*"; }

check() {  # check NAME EXPECTED_RC COMMAND...: run it, stdout in $work/out, stderr in $work/err
  local name=$1 want=$2; shift 2
  "$@" >"$work/out" 2>"$work/err"; local rc=$?
  if [[ $rc == "$want" ]]; then pass; else fail "$name: exit $rc, expected $want"; sed 's/^/  stderr: /' "$work/err"; fi
}
expect_grep() {  # expect_grep NAME PATTERN FILE
  if grep -qE -- "$2" "$3"; then pass; else fail "$1: /$2/ not in $3"; sed 's/^/  /' "$3" | head -20; fi
}
expect_lines() {  # expect_lines NAME N FILE
  local n; n=$(wc -l <"$3")
  if [[ $n == "$2" ]]; then pass; else fail "$1: $n lines, expected $2"; fi
}
expect_ok() {  # expect_ok NAME COMMAND...: a check that must succeed (output in $work/check)
  local name=$1; shift
  if "$@" >"$work/check" 2>&1; then pass; else fail "$name"; sed 's/^/  /' "$work/check"; fi
}
pycheck() {  # pycheck NAME PYTHON-CODE: passes when the code exits 0
  if "$py" -c "$2" >"$work/py" 2>&1; then pass; else fail "$1"; sed 's/^/  /' "$work/py"; fi
}
expect_no_temp_files() {  # outputs are written to a temporary name and renamed: none may be left
  if ls -a "$work" | grep -q '\.tmp'; then fail "temporary files left: $(ls -a "$work" | grep '\.tmp')"; else pass; fi
}
finish() {
  echo "$passed passed, $failed failed"
  [[ $failed == 0 ]]
}

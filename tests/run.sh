#!/bin/sh
# Runs each cmocka test program given as an argument and prints one closing
# line "tests: N passed, N failed, N skipped".  Exits 1 if any test failed
# or any program did not finish cleanly (a crash counts as a failure).
passed=0 failed=0 skipped=0 bad=""
log=$(mktemp)
for t in "$@"; do
    "$t" >"$log" 2>&1
    rc=$?
    cat "$log"
    p=$(grep -c '^\[       OK \]' "$log")
    f=$(grep -Ec '^\[  (FAILED|ERROR)   ?\] [A-Za-z_]' "$log")
    s=$(grep -c '^\[  SKIPPED \] [A-Za-z_]' "$log")
    run=$(sed -n 's/^\[==========\] \([0-9]*\) test(s) run\..*/\1/p' "$log" | tail -n 1)
    passed=$((passed + p)); skipped=$((skipped + s))
    if [ "$rc" -ne 0 ] || [ -z "$run" ]; then
        # count at least one failure for a program that crashed or failed
        [ "$f" -gt 0 ] || f=1
        bad="$bad $t"
    fi
    failed=$((failed + f))
done
rm -f "$log"
[ -z "$bad" ] || echo "failing programs:$bad"
echo "tests: $passed passed, $failed failed, $skipped skipped"
[ "$failed" -eq 0 ] && [ -z "$bad" ]

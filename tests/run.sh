#!/bin/sh
# Runs each cmocka test program given as an argument and prints one closing
# line "tests: N passed, N failed, N skipped", preceded by one line per
# skipped test with the reason the test gave (tu_skip in testutil.h).
# Exits 1 if any test failed or any program did not finish cleanly (a crash
# counts as a failure).
#
# Counts come from the lines cmocka prints while the tests run, up to
# "[==========] N test(s) run.": its closing summary lists every skipped
# and failed test a second time.
passed=0 failed=0 skipped=0 bad=""
log=$(mktemp)
for t in "$@"; do
    "$t" >"$log" 2>&1
    rc=$?
    cat "$log"
    counts=$(awk -v prog="$t" '
        /^\[==========\] Running / { on = 1; why = "" }
        /^\[==========\] [0-9]+ test\(s\) run\./ { on = 0; run = 1 }
        !on { next }
        /^\[       OK \] / { p++ }
        /^\[  (FAILED|ERROR)   ?\] [A-Za-z_]/ { f++ }
        /^\[  REASON  \] / { why = substr($0, 14) }
        /^\[  SKIPPED \] [A-Za-z_]/ {
            s++
            printf "skipped: %s (%s): %s\n", $4, prog, why == "" ? "no reason given" : why \
                > "/dev/stderr"
            why = ""
        }
        END { printf "%d %d %d %d\n", p, f, s, run }' "$log" 2>>"$log.skips")
    read -r p f s run <<EOF
$counts
EOF
    passed=$((passed + p)); skipped=$((skipped + s))
    if [ "$rc" -ne 0 ] || [ "$run" -eq 0 ]; then
        # count at least one failure for a program that crashed or failed
        [ "$f" -gt 0 ] || f=1
        bad="$bad $t"
    fi
    failed=$((failed + f))
done
[ -f "$log.skips" ] && cat "$log.skips"
rm -f "$log" "$log.skips"
[ -z "$bad" ] || echo "failing programs:$bad"
echo "tests: $passed passed, $failed failed, $skipped skipped"
[ "$failed" -eq 0 ] && [ -z "$bad" ]

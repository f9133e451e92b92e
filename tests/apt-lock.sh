#!/bin/sh
# scripts/install-deps.sh waits while another apt holds a lock instead of
# failing: holds the package lists' lock (apt-get update) and then dpkg's
# lock (apt-get install) for a few seconds while it runs.  Needs root, apt
# and the network (CI has them); installs nothing new when the build
# dependencies are already there.
set -eu
cd "$(dirname "$0")/.."
if [ "$(id -u)" -ne 0 ] || ! command -v apt-get >/dev/null; then
    echo "apt-lock: skipped (needs root and apt-get)"
    exit 0
fi
log=$(mktemp)
trap 'rm -f "$log"' EXIT
# hold LOCKFILE SECONDS: an fcntl lock, as apt and dpkg take it
hold() {
    python3 -c 'import fcntl, os, sys, time
f = os.open(sys.argv[1], os.O_RDWR | os.O_CREAT, 0o640)
fcntl.lockf(f, fcntl.LOCK_EX)
print("locked", flush=True)
time.sleep(float(sys.argv[2]))' "$1" "$2" &
    sleep 1 # until it holds it
}
hold /var/lib/apt/lists/lock 7
sh scripts/install-deps.sh --update-only >"$log" 2>&1 || { cat "$log"; echo "apt-lock: update failed while the lists were locked" >&2; exit 1; }
wait
grep -q 'waiting' "$log" || { cat "$log"; echo "apt-lock: the lists lock was not met (the test did not hold it)" >&2; exit 1; }
hold /var/lib/dpkg/lock-frontend 4
sh scripts/install-deps.sh >"$log" 2>&1 || { cat "$log"; echo "apt-lock: install failed while dpkg was locked" >&2; exit 1; }
wait
echo "apt-lock: install-deps.sh waited for both locks"

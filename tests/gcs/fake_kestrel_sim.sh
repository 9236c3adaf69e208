#!/bin/sh
# Stand-in for kestrel-sim in tests of `kestrel sim` / `kestrel demo` process handling: accepts the
# real program's options, creates the --pty-link symlink (to /dev/null) and runs until SIGINT.
# FAKE_SIM_EXIT=N makes it exit with N right after creating the link.
link=""
while [ $# -gt 0 ]; do
  case "$1" in
    --pty-link) link="$2"; shift 2 ;;
    --vehicle|--scenario|--seed|--lockstep) shift 2 ;;
    *) echo "fake kestrel-sim: unknown argument $1" >&2; exit 2 ;;
  esac
done
[ -n "$link" ] || { echo "fake kestrel-sim: --pty-link missing" >&2; exit 2; }
ln -s /dev/null "$link" || exit 1
echo "fake kestrel-sim: pty link $link"
if [ -n "$FAKE_SIM_EXIT" ]; then exit "$FAKE_SIM_EXIT"; fi
trap 'echo "fake kestrel-sim: SIGINT"; exit 0' INT TERM
while :; do sleep 0.05; done

#!/usr/bin/env bash
# One clip through GNU parallel: plan, the segments as parallel jobs, join.
#
#   engines/parallel.sh --input ref.mp4 --rig subject/ -o out.mp4 [--segments N] [--jobs J]
#                       [--sshlogin LOGINS] [--work DIR] [-- plan options...]
#
# --segments: how many segments (default: 2 per job slot). --jobs: processes per host
# (parallel's -j; default: one per 2 cores, each process uses two threads well). --sshlogin:
# parallel's list of hosts ("4/node1,4/node2,:" and so on); the work folder must then be on a
# volume every host mounts at the same path, with retarget installed on each. --work: where
# the plan and segments go (default: a folder beside the output, removed after the join).
# Options after "--" go to `retarget plan` (--set, --config, --track-file, --warm-up, ...).
set -euo pipefail

retarget=${RETARGET:-retarget}
input="" rig="" output="" segments="" jobs="" sshlogin="" work="" keep=0
plan_options=()
while [ $# -gt 0 ]; do
  case "$1" in
    --input|-i) input=$2; shift 2 ;;
    --rig) rig=$2; shift 2 ;;
    -o|--output) output=$2; shift 2 ;;
    --segments) segments=$2; shift 2 ;;
    --jobs|-j) jobs=$2; shift 2 ;;
    --sshlogin) sshlogin=$2; shift 2 ;;
    --work) work=$2; keep=1; shift 2 ;;
    --) shift; plan_options=("$@"); break ;;
    *) echo "parallel.sh: unknown option $1 (see the header of $0)" >&2; exit 2 ;;
  esac
done
if [ -z "$input" ] || [ -z "$rig" ] || [ -z "$output" ]; then
  echo "parallel.sh: --input, --rig and -o are required" >&2; exit 2
fi
command -v parallel >/dev/null || { echo "parallel.sh: GNU parallel is not installed (apt-get install parallel)" >&2; exit 2; }

cores=$(nproc)
jobs=${jobs:-$(( cores > 1 ? cores / 2 : 1 ))}
segments=${segments:-$(( 2 * jobs ))}
if [ -z "$work" ]; then
  work=$(mktemp -d "$(dirname "$output")/.retarget-segments.XXXXXX")
else
  mkdir -p "$work"
fi
trap '[ "$keep" = 1 ] || rm -rf "$work"' EXIT

"$retarget" plan --input "$input" --rig "$rig" --segments "$segments" -o "$work/plan.json" \
  --overwrite "${plan_options[@]}"
remote=()
[ -n "$sshlogin" ] && remote=(--sshlogin "$sshlogin" --workdir "$PWD")
# --retries: a segment that fails (a lost host) runs again; a finished one is skipped.
parallel --halt now,fail=1 --retries 2 -j "$jobs" "${remote[@]}" \
  "$retarget" -q --plan "$work/plan.json" --segment {} ::: $(seq 0 $(( segments - 1 )))
"$retarget" join "$work/plan.json" -o "$output" --overwrite

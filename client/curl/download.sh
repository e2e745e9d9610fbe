#!/bin/sh
# Downloads sample K (default 0) of a SUCCEEDED job as JSON or GLB (default glb) into the current
# folder (or $OUT_DIR) and prints the file's path.
#   download.sh JOB_ID [K] [json|glb]
# $HOIDINI_URL (default http://127.0.0.1:8080), $HOIDINI_API_KEY when the server needs a key.
set -eu
. "$(dirname "$0")/common.sh"

if [ $# -lt 1 ] || [ $# -gt 3 ]; then
  sed -n '2,6s/^# \{0,1\}//p' "$0" >&2
  exit 2
fi
id=$1
k=${2:-0}
ext=${3:-glb}
check_id "$id"
printf '%s' "$k" | grep -Eq '^[0-9]{1,4}$' || die "K must be a sample number, got '$k'"
case $ext in json|glb) ;; *) die "the format must be json or glb, got '$ext'" ;; esac

out="${OUT_DIR:-.}/${id}_sample_${k}.${ext}"
tmp="$out.part"
trap 'rm -f "$tmp"' EXIT INT TERM
code=$(hcurl -o "$tmp" -w '%{http_code}' "$HOIDINI_URL/v1/jobs/$id/samples/$k.$ext") || die "cannot reach $HOIDINI_URL"
if [ "$code" != 200 ]; then
  report_error "$code" "$(cat "$tmp")"
  exit 1
fi
mv "$tmp" "$out"
printf '%s\n' "$out"

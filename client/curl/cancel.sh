#!/bin/sh
# Cancels a job and prints its state after the request (CANCELLED, or CANCELLING while a running
# job stops).
#   cancel.sh JOB_ID
# $HOIDINI_URL (default http://127.0.0.1:8080), $HOIDINI_API_KEY when the server needs a key.
set -eu
. "$(dirname "$0")/common.sh"

[ $# -eq 1 ] || { sed -n '2,5s/^# \{0,1\}//p' "$0" >&2; exit 2; }
id=$1
check_id "$id"
tmp=$(mktemp)
trap 'rm -f "$tmp"' EXIT INT TERM
# -d '' sends Content-Length: 0 (the server refuses a POST without a length).
code=$(hcurl -o "$tmp" -w '%{http_code}' -X POST -d '' "$HOIDINI_URL/v1/jobs/$id:cancel") || die "cannot reach $HOIDINI_URL"
answer=$(cat "$tmp")
if [ "$code" != 200 ]; then
  report_error "$code" "$answer"
  exit 1
fi
json_string state "$answer"

#!/bin/sh
# Submits a job to hoidini-server and prints its id.
#   submit.sh FILE.json            a generation request (docs/http-api.md); - reads stdin
#   submit.sh --prompt TEXT --object NAME [--frames N] [--mode M] [--seed S] [--samples K] [--request-id ID]
# $HOIDINI_URL (default http://127.0.0.1:8080), $HOIDINI_API_KEY when the server needs a key.
set -eu
. "$(dirname "$0")/common.sh"

usage() {
  sed -n '2,5s/^# \{0,1\}//p' "$0" >&2
  exit 2
}

# A JSON string of $1 (backslashes, quotes, tabs and newlines escaped).
json_quote() {
  printf '%s' "$1" | sed -e 's/\\/\\\\/g' -e 's/"/\\"/g' -e 's/	/\\t/g' | sed -e ':a' -e 'N' -e '$!ba' -e 's/\n/\\n/g' |
    sed -e 's/^/"/' -e 's/$/"/'
}

body_file=''
prompt='' object='' frames='' mode='' seed='' samples='' request_id=''
[ $# -gt 0 ] || usage
case $1 in
  --*)
    while [ $# -gt 0 ]; do
      [ $# -ge 2 ] || usage
      case $1 in
        --prompt) prompt=$2 ;;
        --object) object=$2 ;;
        --frames) frames=$2 ;;
        --mode) mode=$2 ;;
        --seed) seed=$2 ;;
        --samples) samples=$2 ;;
        --request-id) request_id=$2 ;;
        *) usage ;;
      esac
      shift 2
    done
    if [ -z "$prompt" ] || [ -z "$object" ]; then usage; fi
    body="{\"prompt\":$(json_quote "$prompt"),\"object\":{\"library\":$(json_quote "$object")}"
    for pair in "frames:$frames" "samples:$samples"; do
      v=${pair#*:}
      [ -z "$v" ] && continue
      printf '%s' "$v" | grep -Eq '^[0-9]+$' || die "--${pair%%:*} must be a whole number, got '$v'"
      body="$body,\"${pair%%:*}\":$v"
    done
    [ -n "$mode" ] && body="$body,\"mode\":$(json_quote "$mode")"
    [ -n "$seed" ] && body="$body,\"seed\":$(json_quote "$seed")"
    [ -n "$request_id" ] && body="$body,\"requestId\":$(json_quote "$request_id")"
    body="$body}"
    ;;
  -) [ $# -eq 1 ] || usage; body_file=- ;;
  *) [ $# -eq 1 ] || usage; [ -r "$1" ] || die "cannot read $1"; body_file=$1 ;;
esac

tmp=$(mktemp)
trap 'rm -f "$tmp"' EXIT INT TERM
if [ -n "$body_file" ]; then
  code=$(hcurl -o "$tmp" -w '%{http_code}' -H 'Content-Type: application/json' --data-binary "@$body_file" \
    "$HOIDINI_URL/v1/jobs") || die "cannot reach $HOIDINI_URL"
else
  code=$(hcurl -o "$tmp" -w '%{http_code}' -H 'Content-Type: application/json' --data-binary "$body" \
    "$HOIDINI_URL/v1/jobs") || die "cannot reach $HOIDINI_URL"
fi
answer=$(cat "$tmp")
if [ "$code" != 200 ]; then
  report_error "$code" "$answer"
  printf '%s' "$answer" | grep -o '"field":"[^"]*","description":"[^"]*"\|"description":"[^"]*","field":"[^"]*"' >&2 || true
  exit 1
fi
id=$(json_string id "$answer")
[ -n "$id" ] || die "no job id in the answer: $answer"
printf '%s\n' "$id"

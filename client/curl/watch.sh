#!/bin/sh
# Follows a job's event stream and prints one line per state change, warning and progress event; exits 0
# when the job SUCCEEDED, 1 when it FAILED or was CANCELLED (or the stream could not be followed).
#   watch.sh JOB_ID
# $HOIDINI_URL (default http://127.0.0.1:8080), $HOIDINI_API_KEY when the server needs a key.
set -eu
. "$(dirname "$0")/common.sh"

[ $# -eq 1 ] || { sed -n '2,5s/^# \{0,1\}//p' "$0" >&2; exit 2; }
id=$1
check_id "$id"

marks=$(mktemp -d)
trap 'rm -rf "$marks"' EXIT INT TERM

# Reads one connection's events: prints the lines, notes the last event id and the final state.
follow() {
  while IFS= read -r line; do
    line=$(printf '%s' "$line" | tr -d '\r')
    case $line in
      'id: '*) printf '%s\n' "${line#id: }" > "$marks/id" ;;
      'event: '*) event=${line#event: } ;;
      'data: '*)
        data=${line#data: }
        case ${event:-} in
          progress)
            fraction=$(json_number fraction "$data")
            printf '%s %s %s/%s (%s%%)\n' "$(json_string state "$data")" "$(json_string phase "$data")" \
              "$(json_number "done" "$data")" "$(json_number total "$data")" \
              "$(awk -v f="${fraction:-0}" 'BEGIN { printf "%d", f * 100 }')"
            ;;
          state) json_string state "$data" ;;
          log) printf '%s: %s\n' "$(json_string severity "$data")" "$(json_string message "$data")" ;;
          completed) json_string state "$data" > "$marks/end"; return 0 ;;
          error) printf '%s: the server says: %s\n' "${0##*/}" "$(json_string message "$data")" >&2 ;;
        esac
        ;;
      '') event= ;;
    esac
  done
}

tries=0
while [ ! -s "$marks/end" ] && [ "$tries" -lt 5 ]; do
  tries=$((tries + 1))
  if [ -s "$marks/id" ]; then
    hcurl -N -H "Last-Event-ID: $(cat "$marks/id")" "$HOIDINI_URL/v1/jobs/$id:streamEvents" | follow || true
  else
    hcurl -N "$HOIDINI_URL/v1/jobs/$id:streamEvents" | follow || true
  fi
  [ -s "$marks/end" ] && break
  # The stream ended early (a 204 after the end, a restart, a proxy): the job's state says whether it is over.
  answer=$(hcurl -w '\n%{http_code}' "$HOIDINI_URL/v1/jobs/$id") || answer=
  code=$(printf '%s\n' "$answer" | tail -n 1)
  body=$(printf '%s\n' "$answer" | sed '$d')
  if [ "$code" != 200 ]; then
    report_error "${code:-000}" "$body"
    exit 1
  fi
  case $(json_string state "$body") in
    SUCCEEDED|FAILED|CANCELLED) json_string state "$body" > "$marks/end" ;;
    *) sleep 1 ;;
  esac
done

[ -s "$marks/end" ] || die "lost the stream of $id"
final=$(cat "$marks/end")
printf '%s\n' "$final"
[ "$final" = SUCCEEDED ]

# Shared by the hoidini-server curl scripts (sourced, not run): the base URL, the API key, and
# hcurl, which is curl with the key's header when $HOIDINI_API_KEY is set.
HOIDINI_URL=${HOIDINI_URL:-http://127.0.0.1:8080}
HOIDINI_URL=${HOIDINI_URL%/}

hcurl() {
  if [ -n "${HOIDINI_API_KEY:-}" ]; then
    curl -sS -H "Authorization: Bearer $HOIDINI_API_KEY" "$@"
  else
    curl -sS "$@"
  fi
}

die() {
  printf '%s: %s\n' "${0##*/}" "$*" >&2
  exit 1
}

# The value of a top-level string field of a one-line JSON text ("id", "state", "message").
json_string() {
  printf '%s\n' "$2" | sed -n "s/.*\"$1\":\"\\([^\"]*\\)\".*/\\1/p"
}

# The value of a number field ("done", "total", "fraction").
json_number() {
  printf '%s\n' "$2" | sed -n "s/.*\"$1\":\\(-\\{0,1\\}[0-9][0-9.eE+-]*\\).*/\\1/p"
}

# A job id as the server makes them (2..64 of [a-z0-9-]); anything else stops the script.
check_id() {
  printf '%s' "$1" | grep -Eq '^[a-z0-9][a-z0-9-]{1,63}$' || die "not a job id: '$1'"
}

# Prints an error answer's message (the envelope's error.message) on stderr.
report_error() {
  msg=$(json_string message "$2")
  printf '%s: HTTP %s: %s\n' "${0##*/}" "$1" "${msg:-$2}" >&2
}

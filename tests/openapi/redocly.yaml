# Redocly CLI configuration of tests/openapi/lint.sh (api/openapi.yaml).
# recommended-strict: the recommended rules with every warning raised to an error, so that a
# warning fails the ctest entry openapi_lint too. No rule is turned off: the AIP-136 custom-method
# paths (/v1/jobs/{id}:cancel, :wait, :streamEvents) pass path-parameters-defined,
# no-identical-paths and no-ambiguous-paths as they are.
extends:
  - recommended-strict

#!/bin/sh
# Gate a controller against the reference in CI.
#
# Installs the suite from a source checkout, runs `falsify gate` on the
# candidate and leaves the reports in $REPORT_DIR: junit.xml for the CI's
# test view, report.html and report.md for people, summary.json for tools.
# The exit code is the gate's: 0 every check passed, 1 a check found
# something, 2 bad usage or bad input.
#
# Settings (environment variables, with their defaults):
#   SUITE_DIR   a source checkout of the suite           .
#   CANDIDATE   the candidate's command line             python3 examples/external/python/cbfqp_candidate.py
#   REFERENCE   the reference controller kind            cbfqp
#   GATE_ARGS   further options of falsify gate          --reference-solver osqp --budget 2
#   REPORT_DIR  where the reports go                     gate-report
set -eu

SUITE_DIR="${SUITE_DIR:-.}"
CANDIDATE="${CANDIDATE:-python3 examples/external/python/cbfqp_candidate.py}"
REFERENCE="${REFERENCE:-cbfqp}"
GATE_ARGS="${GATE_ARGS:---reference-solver osqp --budget 2}"
REPORT_DIR="${REPORT_DIR:-gate-report}"

python -m pip install "$SUITE_DIR"
falsify --version
# GATE_ARGS is split into words on purpose
# shellcheck disable=SC2086
falsify gate --controller-cmd "$CANDIDATE" --reference "$REFERENCE" $GATE_ARGS --out "$REPORT_DIR"

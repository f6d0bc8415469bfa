# GitHub Actions: copy to .github/workflows/gate.yml.
# Gates the candidate on every push and pull request; the job fails when
# the gate exits 1 (a regression) or 2 (bad usage). The JUnit file feeds the
# pull request's checks; the whole report is kept as an artifact.
#
# In the repository of a candidate, check the suite out beside it and point
# the script at both, e.g.
#   - uses: actions/checkout@v4
#     with: {repository: your-org/cbf-deadlock-falsify, path: suite}
#   - run: make                      # build the candidate
#   - run: sh suite/examples/ci/gate.sh
#     env: {SUITE_DIR: suite, CANDIDATE: ./build/my_controller}
name: gate
on: [push, pull_request]
jobs:
  gate:
    runs-on: ubuntu-latest
    permissions:
      contents: read
      checks: write          # for the test report
    steps:
      - uses: actions/checkout@v4
      - uses: actions/setup-python@v5
        with:
          python-version: "3.11"
      - name: Gate the candidate
        run: sh examples/ci/gate.sh
      - name: Test report
        if: always()
        uses: mikepenz/action-junit-report@v5
        with:
          report_paths: gate-report/junit.xml
          check_name: gate
      - name: Keep the report
        if: always()
        uses: actions/upload-artifact@v4
        with:
          name: gate-report
          path: gate-report/

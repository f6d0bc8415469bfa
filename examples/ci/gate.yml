# Example CI job (GitHub Actions syntax): gate a controller package against
# the reference on every push. The job fails when `falsify gate` exits 1
# (a regression) or 2 (bad usage); junit.xml feeds the CI's test view.
name: gate
on: [push, pull_request]
jobs:
  gate:
    runs-on: ubuntu-latest
    steps:
      - uses: actions/checkout@v4
      - uses: actions/setup-python@v5
        with:
          python-version: "3.11"
      - run: pip install cbf-deadlock-falsify -e .
      - run: falsify gate --controller adapter_controller:make_controller --reference cbfqp --budget 4 --out gate-report
      - if: always()
        uses: actions/upload-artifact@v4
        with:
          name: gate-report
          path: gate-report/

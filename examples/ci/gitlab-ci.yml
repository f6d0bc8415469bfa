# GitLab CI: copy to .gitlab-ci.yml (or include it).
# Gates the candidate in every pipeline; the job fails when the gate exits
# 1 (a regression) or 2 (bad usage). GitLab reads the JUnit file into the
# merge request's test report; the whole report is kept as an artifact.
#
# In the repository of a candidate, bring the suite in (a submodule, or a
# clone in before_script) and set SUITE_DIR and CANDIDATE, e.g.
#   variables: {SUITE_DIR: suite, CANDIDATE: ./build/my_controller}
gate:
  image: python:3.11
  script:
    - sh examples/ci/gate.sh
  artifacts:
    when: always
    paths:
      - gate-report/
    reports:
      junit: gate-report/junit.xml

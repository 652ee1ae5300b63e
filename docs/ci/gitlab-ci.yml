# .gitlab-ci.yml job: lint the repository's assets in merge requests and on the default branch.
# The Code Quality widget shows new and fixed findings, the Tests tab one test per file and rule family,
# and the HTML report with thumbnails is kept as a browsable artifact. The job fails on errors.
rigcheck:
  stage: test
  image: python:3.12
  rules:
    - if: $CI_PIPELINE_SOURCE == "merge_request_event"
    - if: $CI_COMMIT_BRANCH == $CI_DEFAULT_BRANCH
  script:
    - pip install "rigcheck[fbx] @ git+https://github.com/rigcheck/rigcheck@main"
    - rigcheck lint --output gitlab:gl-code-quality-report.json --output junit:rigcheck-junit.xml --report-dir rigcheck-report .
  artifacts:
    when: always
    expose_as: rigcheck report
    paths:
      - rigcheck-report/
    reports:
      codequality: gl-code-quality-report.json
      junit: rigcheck-junit.xml

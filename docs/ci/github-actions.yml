# .github/workflows/rigcheck.yml: lint the repository's assets on every pull request and push to main.
# Annotations on the changed files (workflow commands), a summary on the run's page, and the findings in
# code scanning (SARIF). The job fails when a diagnostic is at or above fail-on (default: error).
name: rigcheck
on:
  pull_request:
  push:
    branches: [main]
permissions:
  contents: read
  security-events: write # upload-sarif writes code-scanning alerts
jobs:
  rigcheck:
    runs-on: ubuntu-latest
    steps:
      - uses: actions/checkout@v4
      - uses: actions/setup-python@v5
        with:
          python-version: "3.12"
      - name: Install rigcheck
        run: pip install "rigcheck[fbx] @ git+https://github.com/rigcheck/rigcheck@main"
      - name: Lint assets
        run: rigcheck lint --output-format github --output sarif:rigcheck.sarif --output markdown:rigcheck.md .
      - name: Summary
        if: ${{ !cancelled() }}
        run: cat rigcheck.md >> "$GITHUB_STEP_SUMMARY"
      - name: Upload SARIF to code scanning
        if: ${{ !cancelled() }}
        uses: github/codeql-action/upload-sarif@v3
        with:
          sarif_file: rigcheck.sarif
          category: rigcheck

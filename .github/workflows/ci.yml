# The project's CI where users look for it: the same script as every other run,
# .ci/run (install from requirements.lock, lint, tests, the pipeline on config.yaml and
# on .test/config.yaml, the reproduced-bounds check, the SLURM run).
name: ci
on:
  push:
    branches: [main]
  pull_request:
jobs:
  ci:
    runs-on: ubuntu-latest
    timeout-minutes: 60
    steps:
      - uses: actions/checkout@v4
      - uses: actions/setup-python@v5
        with:
          python-version: "3.11"
      - name: install TeX for the report
        run: |
          sudo apt-get update -qq
          sudo apt-get install -y -qq --no-install-recommends latexmk texlive-latex-recommended poppler-utils
      - name: .ci/run
        run: bash .ci/run

# The same checks as `make lint` (and CI), before each commit: `pre-commit install` once.
# Every tool is pinned, to the versions the `test` extra pins (pyproject.toml); mypy runs from
# the project's environment, since it needs the package's own dependencies to check it.
repos:
  - repo: local
    hooks:
      - id: check-added-large-files
        name: no file over 1 MB (a figure the docs use is the exception; add it with --no-verify)
        entry: check-added-large-files --maxkb=1024
        language: python
        additional_dependencies: ["pre-commit-hooks==6.0.0"]
      - id: ruff-format
        name: ruff format --check
        entry: ruff format --check
        language: python
        additional_dependencies: ["ruff==0.17.7"]
        types: [python]
      - id: ruff
        name: ruff check
        entry: ruff check
        language: python
        additional_dependencies: ["ruff==0.17.7"]
        types: [python]
      - id: codespell
        name: codespell
        entry: codespell
        language: python
        additional_dependencies: ["codespell==2.4.3"]
        types_or: [python, markdown, toml, yaml]
      - id: mypy
        name: mypy
        entry: .venv/bin/mypy src/sourceseek
        language: system
        pass_filenames: false
        types: [python]

# The same checks as `make lint` (and CI), before each commit: `pre-commit install` once.
repos:
  - repo: local
    hooks:
      - id: ruff-format
        name: ruff format --check
        entry: .venv/bin/ruff format --check
        language: system
        types: [python]
      - id: ruff
        name: ruff check
        entry: .venv/bin/ruff check
        language: system
        types: [python]
      - id: codespell
        name: codespell
        entry: .venv/bin/codespell
        language: system
        types_or: [python, markdown, toml, yaml]
      - id: mypy
        name: mypy
        entry: .venv/bin/mypy src/sourceseek
        language: system
        pass_filenames: false
        types: [python]

site_name: sourceseek
site_description: Model-free source seeking by wheeled robots
docs_dir: docs
site_dir: site
theme:
  name: material
  features: [navigation.sections, content.code.copy]
nav:
  - Home: index.md
  - Using sourceseek: usage.md
  - Command line: reference/cli.md
  - Designs:
      - Overview: designs/index.md
      - gekf (the paper's): designs/gekf.md
      - durr (baseline): designs/durr.md
      - single-integrator: designs/single-integrator.md
      - zhang: designs/zhang.md
      - cochran: designs/cochran.md
      - scheinker: designs/scheinker.md
      - robust (ours): designs/robust.md
  - Design parameters: reference/design-parameters.md
  - The paper beside ours: paper.md
  - Results (make run): results/report.md
  - Scenarios: scenarios.md
  - Scenario keys: reference/scenario-keys.md
  - Fields, robots, sensors: simulator.md
  - Benchmark suites: suites.md
  - The safety layer: safety.md
  - The safety layer, measured: safety-results.md
  - Sensors that lag: sensor-lag.md
  - Sensors that lag, measured: sensor-lag-results.md
  - Beside IR-SIM: irsim.md
  - Tuning, sweeps, clusters: tuning.md
  - Benchmarks: benchmarks.md
  - Benchmark output: bench-output.md
  - Hardening (hostile input, re-run): hardening.md
  - ROS 2: ros.md
  - ROS 2 parameters: reference/ros-parameters.md
  - TurtleBot3 guide: turtlebot3.md
  - Architecture and contributing: architecture.md
  - The import graph: reference/import-graph.md
  - API: api.md
markdown_extensions:
  - tables
  - admonition
  - pymdownx.superfences:
      custom_fences:
        - name: mermaid
          class: mermaid
          format: !!python/name:pymdownx.superfences.fence_code_format
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [src]
          options:
            docstring_style: numpy
            show_source: false
            heading_level: 3
validation:
  links:
    not_found: warn
    anchors: warn

# The documentation site: `mkdocs serve` to read it while writing, `mkdocs build --strict` to
# build it with warnings as errors (tests/test_docs.py does, and runs the pages' examples).
# The reference pages are generated from the code at build time by docs/hooks/reference.py.
site_name: wbc
site_description: Optimisation-based whole-body control of manipulators in contact
repo_name: wbc
docs_dir: docs
strict: true
exclude_docs: |
  hooks/
hooks:
  - docs/hooks/reference.py
theme:
  name: material
  features:
    - content.code.copy
    - navigation.sections
    - navigation.top
    - search.highlight
  palette:
    - scheme: default
markdown_extensions:
  - admonition
  - attr_list
  - tables
  - toc:
      permalink: true
  - pymdownx.highlight
  - pymdownx.superfences
plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          options:
            docstring_style: google
            show_source: false
            show_root_heading: false
            show_signature_annotations: true
            members_order: source
            filters: ["!^_"]
            docstring_options:
              warn_missing_types: false
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
nav:
  - Home: index.md
  - Getting started: getting-started.md
  - Concepts:
      - The tick: concepts/tick.md
      - The plant: concepts/plant.md
      - Declarations: concepts/declarations.md
  - How-to:
      - Add a task: how-to/task.md
      - Add an updater: how-to/updater.md
      - Add a robot: how-to/robot.md
      - Add a study: how-to/study.md
      - Add a paper pack: how-to/pack.md
  - Guides:
      - The controller on your own robot: on-your-robot.md
      - On a real robot: on-a-real-robot.md
      - MuJoCo as a second plant: mujoco-plant.md
      - Latency, jitter and lost commands: latency-and-jitter.md
      - MCAP logs: mcap-logs.md
      - Interactive tuning: tuning.md
      - Editor support: editor-support.md
  - Fidelity: fidelity.md
  - Performance: performance.md
  - Reference:
      - Commands: reference/commands.md
      - Metrics: reference/metrics.md
      - Time-series columns: reference/columns.md
      - Declaration fields: reference/declarations.md
      - Registered entries: reference/registries.md
  - API:
      - wbc: api/wbc.md
      - wbc.runs.scenario: api/scenario.md
      - wbc.control.controller: api/controller.md
      - wbc.sim.simulator: api/simulator.md
      - wbc.runs.runner: api/runner.md
      - wbc.core.registry: api/registry.md
      - wbc.core.packs: api/packs.md
  - About: about.md

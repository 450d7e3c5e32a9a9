# The docs site: `.venv/bin/mkdocs serve` (http://127.0.0.1:8000) or `.venv/bin/mkdocs build`.
# tests/docs builds it with --strict: a broken link or a page missing from nav fails.
site_name: binform
site_description: Formation control with binary information, on ROS 2 Jazzy (Python)
docs_dir: docs
exclude_docs: |
  hooks/
# Under --strict every one of these fails the build: a page outside nav, a link to a page or
# an anchor that does not exist, an absolute link.
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
theme:
  name: material
  font: false  # no web fonts: the site works offline
  features:
    - navigation.sections
    - navigation.top
    - navigation.footer
    - search.highlight
    - content.code.copy
hooks:
  - docs/hooks/cli_reference.py
plugins:
  - search
  - mkdocstrings:
      default_handler: python
      handlers:
        python:
          paths: [src/binform_sim, src/binform_common, src/binform_agent, src/binform_sensor]
          options:
            docstring_style: sphinx
            show_source: false
            show_root_heading: true
            show_root_full_path: true
            heading_level: 2
            members_order: source
            filters: ["!^_"]
            show_signature_annotations: true
            separate_signature: true
markdown_extensions:
  - tables
  - admonition
  - attr_list
  - md_in_html
  - toc:
      permalink: true
  - pymdownx.highlight
  - pymdownx.inlinehilite
  - pymdownx.details
  - pymdownx.superfences:
      custom_fences:
        - name: mermaid
          class: mermaid
          format: !!python/name:pymdownx.superfences.fence_code_format
extra_javascript:
  # mermaid 11 from the npm registry (MIT, docs/assets/javascripts/mermaid.LICENSE), shipped
  # here so that diagrams draw offline; Material uses it instead of loading one from a CDN.
  - assets/javascripts/mermaid.min.js
nav:
  - Home: index.md
  - Getting started:
      - Install: getting-started/install.md
      - The first run: getting-started/first-run.md
      - A first look at a bag: getting-started/first-bag.md
  - Concepts:
      - The binary law and the information boundary: concepts/binary-law.md
      - The lockstep protocol: concepts/lockstep.md
      - Nodes, topics and what each node knows: concepts/nodes-and-topics.md
      - Placement: concepts/placement.md
  - Tutorials:
      - Reproduce the paper: tutorials/reproduce-the-paper.md
      - Your own team: tutorials/your-own-team.md
      - Imperfect sensing: tutorials/imperfect-sensing.md
      - A live view in Foxglove: tutorials/foxglove.md
      - Launch scripts and a node of your own: tutorials/launch-scripts.md
      - Realtime mode: tutorials/realtime.md
      - Agents on separate hosts: tutorials/separate-hosts.md
      - A sweep: tutorials/sweep.md
  - How-to:
      - Recover a bag: how-to/recover-a-bag.md
      - Compare runs: how-to/compare-runs.md
      - Analyse a run in Python: how-to/python.md
      - Replay a bag: how-to/replay.md
      - Animate a run: how-to/animate.md
      - Inspect a live run: how-to/inspect.md
  - Reference:
      - Command line: reference/cli.md
      - Scenario file: reference/scenario.md
      - Sensing models: reference/sensing.md
      - Topics and messages: reference/topics.md
      - run.json and metrics.json: reference/run-files.md
      - Python API: reference/python-api.md
      - What happens when: reference/faults.md
  - Performance: performance.md
  - Contributors:
      - Architecture: contributors/architecture.md
      - Layout: contributors/layout.md
      - Tests and docs: contributors/tests-and-docs.md

site_name: fltune
site_description: Control design for flexible-link robot arms - FL-VB-PSMC parameter sets, verified and ready to flash
repo_url: https://github.com/fltune/fltune
docs_dir: docs
site_dir: site
strict: true
theme:
  name: material
  features:
    - navigation.sections
    - content.code.copy
nav:
  - Home: index.md
  - Getting started: getting-started.md
  - Robot description: robot-description.md
  - Commands:
      - Identification: identification.md
      - Design: design.md
      - Verify and tune: verify.md
      - Export and firmware: firmware-integration.md
      - Simulator: simulator.md
      - Sweeps and clusters: sweep.md
      - Python API: api.md
  - Theory:
      - Modal model: theory-modal-model.md
      - Controllers: theory-controllers.md
  - Reference:
      - Performance: performance.md
      - Contracts: contracts.md
      - Developer guide: developer-guide.md
plugins:
  - search
  - mkdocstrings:
      handlers:
        python:
          paths: [.]
          options:
            docstring_style: numpy
            show_signature_annotations: false
markdown_extensions:
  - tables
  - toc:
      permalink: true
  - admonition
  - pymdownx.superfences
  - pymdownx.arithmatex:
      generic: true
validation:
  omitted_files: warn
  absolute_links: warn
  unrecognized_links: warn
  anchors: warn
